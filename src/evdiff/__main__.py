"""`python -m evdiff ...`: the same as the `evdiff` command."""

from evdiff.cli import main

main()
