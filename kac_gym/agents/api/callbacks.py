"""learn()'s callbacks (SB3's, a list of them, or a plain callable) and its progress bar."""

from __future__ import annotations

__all__ = ["FunctionCallback", "progress_bar", "wrap_callback"]


def progress_bar(total: int):
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="step", dynamic_ncols=True)


class FunctionCallback:
    """Adapter for a plain callable ``f(locals, globals) -> bool`` (SB3's ConvertCallback)."""

    def __init__(self, fn) -> None:
        self.fn = fn
        self.locals: dict = {}

    def init_callback(self, model) -> None:
        self.model = model

    def on_training_start(self, locals_, globals_) -> None:
        self.globals = globals_

    def on_rollout_start(self) -> None: ...

    def update_locals(self, locals_) -> None:
        self.locals = locals_

    def on_step(self) -> bool:
        result = self.fn(self.locals, self.globals)
        return True if result is None else bool(result)

    def on_rollout_end(self) -> None: ...

    def on_training_end(self) -> None: ...


def wrap_callback(callback):
    if callback is None:
        return None
    if isinstance(callback, (list, tuple)):
        from stable_baselines3.common.callbacks import CallbackList

        return CallbackList(list(callback))
    if hasattr(callback, "init_callback") and hasattr(callback, "on_step"):
        return callback
    if callable(callback):
        return FunctionCallback(callback)
    raise ValueError(f"callback must be an SB3 BaseCallback, a list of them or a callable, got {callback!r}")
