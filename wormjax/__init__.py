"""wormjax: design, simulate and train worm-inspired LTC neural controllers in JAX.

Layers (imports point down): ``circuit`` (build-time descriptions) <- ``dynamics`` (pure JAX
Eq. 1) <- ``legacy`` (the authors' kinematic rover and closed loop); ``io`` reads and writes files;
``cli`` is the shell.
"""

__version__ = "0.1.0"
