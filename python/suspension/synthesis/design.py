"""The result of a synthesis or an analysis: gains, gamma, certificate, solver facts, and the
independent verification."""

from __future__ import annotations

from dataclasses import dataclass, field

from .lmi import Verification


@dataclass
class Design:
    """``K`` the gain (or a list per mode or rule), ``gamma`` the certified H-infinity bound
    from w to z1, ``certificate`` the solved matrices in original units (for example the
    Lyapunov matrix ``P``), ``verification`` the largest normalised eigenvalue of each rebuilt
    inequality (all negative when ``verified``), ``hinf_norm`` the true closed-loop H-infinity
    norm from w to z1 without delay (per vertex or mode where there are several), and for the
    delay designs ``delayed_hinf_norm`` {constant delay (s): [norm per vertex]} from the exact
    delayed frequency response (a true norm: the LMI certifies stability at those delays)."""

    theorem: str
    K: object
    gamma: float
    certificate: dict = field(default_factory=dict)
    status: str = ""
    compile_time: float = 0.0
    solve_time: float = 0.0
    verification: Verification = field(default_factory=Verification)
    hinf_norm: object = None
    delayed_hinf_norm: dict | None = None
    settings: dict = field(default_factory=dict)

    @property
    def verified(self) -> bool:
        return self.verification.ok

    def controller(self, u_max: float | None = None, **law_options):
        """The native simulator's controller spec for this design: state feedback, one gain
        per fault mode (Theorem 4.2), or the sliding-mode law over the design's rules and
        surface (Theorem 6.1; ``law_options`` such as lambda_, eta go to SlidingMode), or the
        dynamic output feedback (Chapter 3.3)."""
        from ..controllers import ModeFeedback, OutputFeedback, SlidingMode, StateFeedback

        if self.theorem == "Theorem 6.1":
            return SlidingMode(
                self.K, self.settings["ranges"], self.certificate["G"], u_max=u_max, **law_options
            )
        if isinstance(self.K, OutputFeedback):
            k = self.K
            return OutputFeedback(k.Ac, k.Acd, k.Bc, k.Cc, C=k.C, u_max=u_max)
        if isinstance(self.K, list | tuple):
            return ModeFeedback(self.K, u_max=u_max)
        return StateFeedback(self.K, u_max=u_max)

    def __repr__(self) -> str:
        norm = self.hinf_norm
        norm_text = f", hinf_norm={norm:.4f}" if isinstance(norm, float) else ""
        return (
            f"Design({self.theorem}: gamma={self.gamma:.4f}{norm_text}, verified={self.verified}, "
            f"status={self.status!r}, solve {self.solve_time:.2f} s)"
        )
