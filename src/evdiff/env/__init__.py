"""A Gymnasium environment around the evdiff car (needs the ``gym`` extra:
``pip install 'evdiff[gym]'``)."""

from evdiff.env.torque_vectoring import OBS_NAMES, TorqueVectoringEnv

__all__ = ["OBS_NAMES", "TorqueVectoringEnv"]
