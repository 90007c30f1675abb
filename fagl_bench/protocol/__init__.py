"""The protocol: what produces rows. A method's grasps in the world (episode), a run's attempts
(evaluate, pool, workers), a training (train, collect), the stored results (store, run, networks).
Nothing here reads a table; the report (fagl_bench.report) reads what this writes."""
