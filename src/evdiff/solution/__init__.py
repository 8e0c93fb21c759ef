"""Simulation results: named signals with units."""

from evdiff.solution.solution import SIGNALS, Solution


def plot(solutions, path=None, signals=None, ax=None, labels=None):
    """Overlay several solutions in one figure (:func:`evdiff.solution.plotting.plot_solutions`)."""
    from evdiff.solution.plotting import plot_solutions

    return plot_solutions(solutions, path=path, signals=signals, ax=ax, labels=labels)


__all__ = ["SIGNALS", "Solution", "plot"]
