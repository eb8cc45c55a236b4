# dimkit_matching: see docs/architecture.md; sources arrive with its issue.
