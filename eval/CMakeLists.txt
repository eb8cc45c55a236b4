# dimkit_eval: see docs/architecture.md; sources arrive with its issue.
