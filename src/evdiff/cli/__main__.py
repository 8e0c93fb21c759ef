"""`python -m evdiff.cli ...`: the same as the `evdiff` command."""

from evdiff.cli import main

main()
