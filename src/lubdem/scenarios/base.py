"""What every scenario shares: its measurements survive a checkpoint."""

from __future__ import annotations


class Checkpointed:
    """Keeps the measurements named in ``CHECKPOINT`` (plain attributes holding numbers,
    booleans, None or tuples of them) in checkpoints, as JSON, so a restarted run reports
    exactly what the uninterrupted one would."""

    CHECKPOINT: tuple[str, ...] = ()

    def state_dict(self) -> dict:
        return {name: getattr(self, name) for name in self.CHECKPOINT}

    def load_state_dict(self, state: dict) -> None:
        for name in self.CHECKPOINT:
            value = state[name]
            setattr(self, name, tuple(value) if isinstance(value, list) else value)
