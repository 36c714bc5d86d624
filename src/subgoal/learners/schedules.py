"""Exploration schedules."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class EpsilonConfig:
    """eps(i) = eps_min + (eps_max - eps_min) * decay**i, i the 0-based episode.

    Defaults: the original code, which Table A.3 words as "decay 0.65 to 0.1":
    eps(0) = 0.65, eps(5000) = 0.127, eps(10000) = 0.101.

    Attributes:
        eps_max: The first episode's exploration rate (Table A.3: 0.65).
        eps_min: The rate it decays to (Table A.3: 0.1).
        decay: The factor per episode (the original code: 0.9994).
    """

    eps_max: float = 0.65
    eps_min: float = 0.1
    decay: float = 0.9994

    def validate(self) -> None:
        for name in ("eps_max", "eps_min", "decay"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"epsilon.{name} must lie in [0, 1], got {value}")
        if self.eps_min > self.eps_max:
            raise ValueError(f"epsilon.eps_min ({self.eps_min}) exceeds epsilon.eps_max ({self.eps_max})")

    def __call__(self, episode: int) -> float:
        return self.eps_min + (self.eps_max - self.eps_min) * self.decay**episode
