"""The one time loop of every scene and method: :mod:`~sphpf.driver.schedule` (when a run
steps, records and stops), :mod:`~sphpf.driver.loop` (the loop over any stepper:
checkpoints, resume, stop requests, the blow-up guard, progress, timings),
:mod:`~sphpf.driver.probes` (one object per diagnostic), :mod:`~sphpf.driver.outputs` (the
result dataset) and :func:`~sphpf.driver.run.run_scene` (them composed)."""
