"""The learned shooter's side of the product: the only package that imports stable-baselines3.

``vecenv.ShooterVecEnv`` exposes the batched simulator as an SB3 ``VecEnv``. Importing this
package does not import torch or SB3; the submodules do.
"""

__all__ = ["ShooterVecEnv"]


def __getattr__(name: str):
    if name == "ShooterVecEnv":
        from asi_design.policy.vecenv import ShooterVecEnv

        return ShooterVecEnv
    raise AttributeError(name)
