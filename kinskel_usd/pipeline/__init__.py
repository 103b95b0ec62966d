"""Stages over plain data and the one runner that runs them (no ``pxr`` here).

- :mod:`.runner`: :class:`~.runner.Stage`, :func:`~.runner.run_stages` (timing, warnings,
  progress, caching), :func:`~.runner.replace_stage`, :func:`~.runner.insert_stage`;
- :mod:`.stage_cache`: stage results on disk, keyed on their inputs and options;
- :mod:`.rig`: the rig's stages, :data:`~.rig.RIG_STAGES` and :func:`~.rig.rig_mesh`.
"""
