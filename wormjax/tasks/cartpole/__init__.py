"""Cart-pole balancing in MJX, the task added to show that adding a task is cheap
(``docs/adding_a_task.md``): ``limits`` (the task's numbers), ``env`` (the MJCF and pure
``reset``/``step``), ``controller`` (a 14-neuron circuit by the five design rules), ``task`` (costs,
evaluation, figures), ``spec`` (the ``[task]`` config and the registry entry), ``report`` (the
weight-noise check), ``viz``."""
