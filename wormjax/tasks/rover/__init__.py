"""The paper's reverse parallel parking on a faithful skid-steer Pioneer 3-AT (issue 18; in progress).

So far: :mod:`wormjax.tasks.rover.robot` (the model ``robots/p3at_skid/p3at.xml``, its command map
with the real track, pose helpers). No environment yet; the old task
(:mod:`wormjax.tasks.parking`) stays registered until this one replaces it.
"""
