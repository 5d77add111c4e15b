"""The parameters of the method, validated in one place."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from .errors import InputError
from .output_rules import OUTPUT_RULES

#: The paper's defaults (Section 4.1–4.2).
DEFAULT_TAUS = (0.001, 0.005, 0.01)
DEFAULT_GAMMA = 0.75
DEFAULT_SAMPLE_RATIO = 0.05
#: Beyond the paper: at most this many Gaussian centres (0: no limit). An
#: atom's width is set by k, not by the vertex count, so past about 40K
#: vertices 5 % of them crowd ever more centres into each atom's width,
#: and atoms overlap ever more, so coding costs grow faster than their
#: number; at 53K vertices and k = 100 the cap costs 0.003 of transfer
#: error (``python -m bench sample_cap``, docs/parameters.md).
DEFAULT_MAX_SAMPLES = 2000
DEFAULT_RHO = 0.75
DEFAULT_K = 100
COEFFICIENT_METHODS = ("sparse", "lstsq")


@dataclass(frozen=True)
class Settings:
    """Everything that shapes the basis and the coefficients.

    Attributes:
        k: eigenpairs on the source (k_M).
        k_target: eigenpairs on the target (k_N); ``None`` means the same as k.
        taus: spread(s) τ of the spectral Gaussians (eq. 6), any number > 0.
        gamma: binarisation threshold γ in (0, 1) (Alg. 1).
        sample_ratio: share of vertices taken as Gaussian centres, in (0, 1].
        max_samples: at most this many centres (0: no limit, the paper's rule at any size).
        coefficients: ``"sparse"`` (Batch-OMP, eq. 9) or ``"lstsq"`` (eq. 8).
        rho: ρ ≥ 0, the price of one atom in eq. 9 (see ``coding.sparse_coefficients``).
        seed: seeds the first farthest-point sample.
        output_rule: how a transfer makes the target's weights
            (``ib_addon.output_rules``): ``"hybrid"`` (default: the point
            map's pull-back where the map is continuous, the indicator basis
            where it tears), ``"ib"`` (the paper's eq. 13 alone) or
            ``"pointmap"`` (the pull-back alone).
    """

    k: int = DEFAULT_K
    k_target: int | None = None
    taus: tuple[float, ...] = field(default=DEFAULT_TAUS)
    gamma: float = DEFAULT_GAMMA
    sample_ratio: float = DEFAULT_SAMPLE_RATIO
    max_samples: int = DEFAULT_MAX_SAMPLES
    coefficients: str = "sparse"
    rho: float = DEFAULT_RHO
    seed: int = 0
    output_rule: str = "hybrid"

    def __post_init__(self):
        object.__setattr__(self, "taus", tuple(float(t) for t in self.taus))
        if int(self.k) != self.k or self.k < 2:
            raise InputError(f"k must be an integer of at least 2, got {self.k}")
        if self.k_target is not None and (int(self.k_target) != self.k_target or self.k_target < 2):
            raise InputError(f"k-target must be an integer of at least 2, got {self.k_target}")
        if not self.taus:
            raise InputError("at least one tau is needed")
        if any(not (t > 0 and t < float("inf")) for t in self.taus):
            raise InputError(f"every tau must be a finite number > 0, got {list(self.taus)}")
        if not (0.0 < self.gamma < 1.0):
            raise InputError(f"gamma must lie in (0, 1), got {self.gamma}")
        if not (0.0 < self.sample_ratio <= 1.0):
            raise InputError(f"sample ratio must lie in (0, 1], got {self.sample_ratio}")
        if int(self.max_samples) != self.max_samples or self.max_samples < 0:
            raise InputError(f"max samples must be an integer >= 0 (0: no limit), got {self.max_samples}")
        if self.coefficients not in COEFFICIENT_METHODS:
            raise InputError(
                f"coefficients must be one of {', '.join(COEFFICIENT_METHODS)}, got {self.coefficients!r}"
            )
        if not (self.rho >= 0 and self.rho < float("inf")):
            raise InputError(f"rho must be a finite number >= 0, got {self.rho}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise InputError(f"seed must be an integer >= 0, got {self.seed}")
        if self.output_rule not in OUTPUT_RULES:
            raise InputError(f"output rule must be one of {', '.join(OUTPUT_RULES)}, got {self.output_rule!r}")

    @property
    def target_k(self) -> int:
        """k_N: ``k_target`` if given, else ``k``."""
        return self.k if self.k_target is None else self.k_target

    def as_dict(self) -> dict:
        data = asdict(self)
        data["taus"] = list(self.taus)
        data["k_target"] = self.target_k
        return data
