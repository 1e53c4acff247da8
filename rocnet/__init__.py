"""RoCNet: 3D point cloud registration with a DGCNN + normal-angle attention descriptor,
Sinkhorn matching with a dustbin, and RANSAC on the best K_c matches.

Importing this package starts nothing (no Ray, no MLflow, no files written).
"""

from rocnet.config import ModelConfig, PoseConfig
from rocnet.model import RoCNet
from rocnet.registration import RegistrationResult, register

__all__ = ["ModelConfig", "PoseConfig", "RoCNet", "RegistrationResult", "register"]
__version__ = "0.1.0"
