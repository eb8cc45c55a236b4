# dimkit_gt: see docs/architecture.md; sources arrive with its issue.
