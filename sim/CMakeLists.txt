# dimkit_sim: see docs/architecture.md; sources arrive with its issue.
