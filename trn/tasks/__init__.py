"""What ``python -m trn.run task=NAME`` can run. A task is ``fn(cfg, tracker, **task_options) -> metrics``:
it reads its inputs from the composed config, may log artifacts through the tracker, and returns a
dict of metrics that the job records and from which ``objective`` is taken."""
