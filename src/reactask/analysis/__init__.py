"""Static analysis of a task spec, before any cell runs: the deadlock verifier and the task's
structure as a graph (what each phase waits on). Imports only ``core`` and ``specs``."""
