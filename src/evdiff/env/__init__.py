"""A Gymnasium environment around the evdiff car (needs the ``gym`` extra:
``pip install 'evdiff[gym]'``)."""

from evdiff.env.torque_vectoring import ACTION_NAMES, OBS_NAMES, TorqueVectoringEnv

__all__ = ["ACTION_NAMES", "OBS_NAMES", "TorqueVectoringEnv"]
