"""The learned shooter's side of the product: the only package that imports stable-baselines3.

:mod:`~asi_design.policy.model` reads and writes model files (arrays, tensors and JSON, never
unpickled) and runs the actor in numpy, :mod:`~asi_design.policy.actor` compiled over all envs
with numpy's actions (what the PPO shooter runs), :mod:`~asi_design.policy.torch_model` the same
actor as a torch module, :mod:`~asi_design.policy.envs` is one incident as a gymnasium environment,
:mod:`~asi_design.policy.vecenv` the batched simulator as an SB3 ``VecEnv`` and
:mod:`~asi_design.policy.train` the training loop (:mod:`~asi_design.policy.warm_start`: from a trained model, with
a memory added; :mod:`~asi_design.policy.memory`: that memory), :mod:`~asi_design.policy.adapt` the fine-tuning on one site
(``--adapt``; :mod:`~asi_design.policy.adapted` reads its record without torch), :mod:`~asi_design.policy.imitate`
the actor taught a scripted shooter's moves (``asi-design imitate``). Importing this package (or its ``model``,
``actor`` and ``memory`` modules, all the PPO shooter needs) does not import torch or SB3; the
other submodules do.
"""

__all__ = ["ShooterVecEnv"]


def __getattr__(name: str):
    if name == "ShooterVecEnv":
        from asi_design.policy.vecenv import ShooterVecEnv

        return ShooterVecEnv
    raise AttributeError(name)
