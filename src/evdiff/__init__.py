"""evdiff: electronic differentials (torque vectoring) for EVs with independent motors.

Data flows one way: parameters -> model -> simulation -> solution -> metrics.
"""

__version__ = "0.1.0"
