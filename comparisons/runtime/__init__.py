"""The machinery every job runs on: exit statuses and the error types of the error
boundary (:mod:`.errors`), worker processes that die with their parent and keep their
freed memory (:mod:`.workers`), and checkpoint files and directory locks that cannot lie
(:mod:`.checkpoints`).  Nothing here knows what a job computes."""
