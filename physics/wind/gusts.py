"""Seeded atmospheric turbulence on top of any wind (frozen turbulence, Taylor's hypothesis).

A gust series is three velocity fluctuations (longitudinal u', lateral v', vertical w') laid out
along the mean wind direction with spacing ``ds`` and convected at the mean speed U: a point at x
sees the fluctuation at ``s = x·d − U·t`` (see :mod:`physics.wind.field`). The series is periodic
(period M·ds) and made by spectral synthesis (Shinozuka & Deodatis 1991): each Fourier mode of the
periodic series gets the amplitude the model's one-sided spectrum assigns to its band and a
seeded random phase, so the same seed gives the same series on every machine.

Spectra, in the cyclic wavenumber k (cycles/m) along the wind, each integrating to σ²:

- ``von_karman`` (IEC 61400-1 Ed. 3 Annex B / ESDU form, length scale Λ m):
  S_u(k) = 4σ_u²Λ / (1 + 70.8 (kΛ)²)^(5/6),
  S_v,w(k) = 4σ²Λ (1 + 188.4 (2kΛ)²) / (1 + 70.8 (2kΛ)²)^(11/6).
- ``dryden`` (MIL-F-8785C, in angular wavenumber Ω = 2πk rad/m):
  Φ_u(Ω) = σ_u² (2Λ/π) / (1 + (ΛΩ)²),  Φ_v,w(Ω) = σ² (Λ/π)(1 + 3(ΛΩ)²) / (1 + (ΛΩ)²)².

Intensity: a float I gives σ_u = I·U (turbulence intensity). ``"IEC-A"``, ``"IEC-B"``,
``"IEC-C"`` give the IEC 61400-1 normal turbulence model σ_u = I_ref (0.75 U + 5.6) with
I_ref = 0.16, 0.14, 0.12. Lateral and vertical σ follow IEC's ratios σ_v = 0.8 σ_u,
σ_w = 0.5 σ_u (``ratios``).

Not modelled: the coherence across the flow (every point on a plane normal to the wind sees the
same fluctuation at the same time), height dependence of σ and Λ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from physics.wind import field as wind  # the package's core (protocol, WindField, samplers)

if TYPE_CHECKING:
    from physics import terrain as terrain_mod

MODELS = ("von_karman", "dryden")
IEC_IREF = {"IEC-A": 0.16, "IEC-B": 0.14, "IEC-C": 0.12}


def iec_sigma(speed: float, i_ref: float) -> float:
    """IEC 61400-1 normal turbulence model: σ_u = I_ref (0.75·speed + 5.6), m/s (speed m/s)."""
    return i_ref * (0.75 * speed + 5.6)


def spectrum(model: str, k: np.ndarray, sigma: float, length: float, component: int) -> np.ndarray:
    """One-sided spectral density (m²/s² per cycle/m) at cyclic wavenumbers ``k`` (cycles/m).

    model: ``"von_karman"`` or ``"dryden"``. sigma: m/s, the component's standard deviation.
    length: m, the integral length scale Λ. component: 0 longitudinal, 1 lateral, 2 vertical.
    ∫₀^∞ S dk = σ².
    """
    k = np.asarray(k, dtype=np.float64)
    s2 = sigma * sigma
    if model == "von_karman":
        if component == 0:
            return 4.0 * s2 * length / (1.0 + 70.8 * (k * length) ** 2) ** (5.0 / 6.0)
        x = (2.0 * k * length) ** 2
        return 4.0 * s2 * length * (1.0 + 188.4 * x) / (1.0 + 70.8 * x) ** (11.0 / 6.0)
    if model == "dryden":
        om = 2.0 * math.pi * k
        a = (length * om) ** 2
        # Φ(Ω) dΩ = S(k) dk with dΩ = 2π dk.
        if component == 0:
            return 2.0 * math.pi * s2 * (2.0 * length / math.pi) / (1.0 + a)
        return 2.0 * math.pi * s2 * (length / math.pi) * (1.0 + 3.0 * a) / (1.0 + a) ** 2
    raise ValueError(f"unknown turbulence model {model!r}: choose one of {MODELS}")


@dataclass(frozen=True)
class GustParams:
    """Static parameters of a gust series.

    intensity: turbulence intensity σ_u/U (float >= 0) or an IEC class ``"IEC-A"|"IEC-B"|"IEC-C"``.
    seed: int, the random phases' seed (same seed → same series).
    model: ``"von_karman"`` or ``"dryden"``.
    length_scale: m, integral length scale Λ (default 30 m: IEC's Λ₁ = 0.7·z at z ≈ 40 m kite
        height; surface-layer values range 10–100 m).
    ratios: (3,) σ_v/σ_u... i.e. (1, σ_v/σ_u, σ_w/σ_u); IEC 61400-1: (1, 0.8, 0.5).
    samples: M, series length (a power of two is fastest). ds: m, spacing; None = Λ/16 capped at
        1 m, which resolves the eddies a 1 m kite feels and, with M = 16384, repeats only after
        ~16 km of air (≈ 50 min at 5 m/s).
    """

    intensity: float | str = 0.1
    seed: int = 0
    model: str = "von_karman"
    length_scale: float = 30.0
    ratios: tuple[float, float, float] = (1.0, 0.8, 0.5)
    samples: int = 16384
    ds: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.intensity, str):
            if self.intensity not in IEC_IREF:
                raise ValueError(
                    f"gust intensity must be a number or one of {sorted(IEC_IREF)}, "
                    f"got {self.intensity!r}"
                )
        elif not (math.isfinite(self.intensity) and self.intensity >= 0):
            raise ValueError(f"gust intensity must be finite and >= 0, got {self.intensity}")
        if self.model not in MODELS:
            raise ValueError(f"unknown turbulence model {self.model!r}: choose one of {MODELS}")
        if not (math.isfinite(self.length_scale) and self.length_scale > 0):
            raise ValueError(f"length scale must be > 0 m, got {self.length_scale}")
        if self.samples < 16:
            raise ValueError(f"gust series needs at least 16 samples, got {self.samples}")
        if self.ds is not None and not self.ds > 0:
            raise ValueError(f"gust spacing ds must be > 0 m, got {self.ds}")
        if len(self.ratios) != 3 or min(self.ratios) < 0:
            raise ValueError(f"ratios must be three numbers >= 0, got {self.ratios}")

    def spacing(self) -> float:
        """ds, m."""
        return self.ds if self.ds is not None else min(self.length_scale / 16.0, 1.0)

    def sigma_u(self, mean_speed: float) -> float:
        """Longitudinal σ (m/s) at mean speed ``mean_speed`` (m/s)."""
        if isinstance(self.intensity, str):
            return iec_sigma(mean_speed, IEC_IREF[self.intensity])
        return float(self.intensity) * mean_speed


def series(params: GustParams, mean_speed: float) -> np.ndarray:
    """The periodic fluctuation series (M, 3) m/s: columns u' (along the wind), v' (lateral,
    +90° from the wind, horizontal), w' (up), at spacing ``params.spacing()`` m.

    Each column has zero mean and standard deviation exactly σ_c: the band of the spectrum the
    periodic series cannot hold (k below 1/(M·ds), above the Nyquist 1/(2ds)) is folded in by
    rescaling, so the set intensity is the intensity felt.
    """
    m, ds = params.samples, params.spacing()
    rng = np.random.default_rng(params.seed)
    n_modes = m // 2 + 1
    k = np.arange(n_modes) / (m * ds)  # cycles/m
    dk = 1.0 / (m * ds)
    out = np.zeros((m, 3))
    sig_u = params.sigma_u(mean_speed)
    for c in range(3):
        sigma = sig_u * params.ratios[c]
        phases = rng.uniform(0.0, 2.0 * math.pi, n_modes)  # drawn even if σ = 0: stable streams
        if sigma == 0.0:
            continue
        s = spectrum(params.model, k, sigma, params.length_scale, c)
        amp = np.sqrt(2.0 * s * dk)  # a cos(kx + φ) has variance a²/2 = S dk
        amp[0] = 0.0  # zero mean
        if m % 2 == 0:
            amp[-1] = 0.0  # the Nyquist mode has no phase freedom; drop it
        # irfft of (M/2)·a·e^{iφ} is Σ a cos(2πkx + φ).
        spec = 0.5 * m * amp * np.exp(1j * phases)
        x = np.fft.irfft(spec, n=m)
        out[:, c] = x * (sigma / x.std())
    return out


class GustyWind:
    """Any :class:`physics.wind.Wind` plus a seeded frozen-turbulence series.

    base: the mean flow (its ``mean_speed`` m/s and ``direction_deg`` give the convection speed
        and the u'/v' axes). Terrain and heading are the base's.
    intensity: σ_u/U (float) or ``"IEC-A|B|C"``. seed: int. model: ``"von_karman"``/``"dryden"``.
    params: full :class:`GustParams` instead (then intensity/seed/model are ignored).
    """

    def __init__(
        self,
        base: wind.Wind,
        intensity: float | str = 0.1,
        seed: int = 0,
        model: str = "von_karman",
        params: GustParams | None = None,
    ) -> None:
        self.base = base
        self.params = params or GustParams(intensity=intensity, seed=seed, model=model)
        self._lay_out()

    def _lay_out(self) -> None:
        """Build the world-frame series for the base's current mean speed and direction."""
        speed = float(self.base.mean_speed)
        d = wind.direction_vector(self.base.direction_deg)
        lateral = np.array([-d[1], d[0], 0.0])
        # The same seed gives the same phases, so a new speed only rescales the series (σ follows
        # the speed through GustParams.sigma_u) and a new direction only turns its axes.
        local = series(self.params, speed)
        # World components: u' along d, v' along the horizontal normal, w' up.
        self.gust = np.ascontiguousarray(
            local[:, :1] * d[None, :]
            + local[:, 1:2] * lateral[None, :]
            + local[:, 2:3] * np.array([0.0, 0.0, 1.0])
        )
        self.gust_meta = np.array([self.params.spacing(), speed, 1.0, 0.0])

    @property
    def evolves(self) -> bool:
        """The base's: the series itself is convected by t inside the field."""
        return self.base.evolves

    def field(self) -> wind.WindField:
        """The base field with ``gust``/``gust_meta`` set; valid until the next ``advance``."""
        return self.base.field()._replace(gust=self.gust, gust_meta=self.gust_meta)

    def sample(self, points: np.ndarray, t: float) -> np.ndarray:
        """Wind (N, 3) m/s at ``points`` (N, 3) m, time ``t`` s."""
        return wind.sample_field(self.field(), points, t)

    def advance(self, t: float, dt: float) -> None:
        """Advance the base wind; the frozen series needs nothing (it is convected by t)."""
        self.base.advance(t, dt)

    def notices(self) -> list[str]:
        """The base's notices (the series itself has none)."""
        return self.base.notices()

    def terrain(self) -> terrain_mod.Heightfield | None:
        """The base's ground."""
        return self.base.terrain()

    @property
    def heading_deg(self) -> float:
        """The base's terrain heading, deg."""
        return self.base.heading_deg

    @property
    def mean_speed(self) -> float:
        """The base's mean speed, m/s (also the series' convection speed)."""
        return self.base.mean_speed

    @property
    def direction_deg(self) -> float:
        """The base's direction, deg (the series' u' axis)."""
        return self.base.direction_deg

    def retune(self, speed: float, direction_deg: float) -> bool:
        """Retune the base; if it accepts, lay the series out again for the new speed (σ and the
        convection speed follow it) and direction (u', v' axes follow it). True if accepted."""
        if not self.base.retune(speed, direction_deg):
            return False
        self._lay_out()
        return True
