"""What a synthetic record is made of (``Shape``) and the named shapes (``SHAPES``) that
``synthetic.generate`` makes records of; ``synthetic`` re-exports them."""

import dataclasses


@dataclasses.dataclass(frozen=True)
class Shape:
    """Parameters of a synthetic record (lab units: s, Hz, MPa, µm, µm/s).

    The mean stick loading rate is drop / (recurrence - mean drop duration) [MPa/s] at
    the initial normal stress; ``small_every`` = n puts one small event (``small_fraction``
    of the stick's rise, lasting half the drop duration) into every n-th stick.
    ``velocity_step`` = (time, factor) multiplies the loading rate; ``normal_step`` =
    (time, new normal stress, duration) moves the normal stress smoothly, at the middle of
    the stick containing ``time``. ``noise`` is the white-noise sigma relative to the mean
    shear stress. ``irregular`` time steps are made by dropping or shifting samples.
    ``junk_normal`` fills the normal-stress column with values 1e-6..3e-3 that are not a
    stress (as some exports do).
    """

    name: str = "custom"
    duration: float = 60.0
    rate_hz: float = 1000.0
    source_hz: float = None
    normal_stress: float = 8.0
    trough: float = 3.0
    drop: float = 0.5
    recurrence: float = 5.0
    cv: float = 0.1
    drop_duration: tuple = (2e-3, 3e-3)
    rollover: float = 0.3
    small_every: int = 0
    small_fraction: float = 0.2
    noise: float = 1e-3
    drift: float = 0.0
    wave: tuple = (0.0, 100.0)
    velocity_step: tuple = None
    normal_step: tuple = None
    irregular: int = 5
    junk_normal: bool = False
    velocity: float = 10.0
    seed: int = 0


def decimated(shape, rate_hz):
    """``shape`` recorded at ``rate_hz`` (generated at its original rate, anti-alias
    filtered and decimated), named ``<name>@<rate>Hz``."""
    source = shape.source_hz or shape.rate_hz
    return dataclasses.replace(shape, name=f"{shape.name}@{rate_hz:g}Hz", rate_hz=rate_hz, source_hz=source)


#: Named shapes. glass_beads and quartz_slow reproduce two 300 s Penn State records written
#: by pandas at 10 Hz (docs/events.md §Synthetic records); the others cover the range of
#: sampling, drop duration, drop size, noise and loading history the detector must handle.
SHAPES = {
    "glass_beads": Shape(
        name="glass_beads",
        duration=300.0,
        rate_hz=10.0,
        source_hz=100.0,
        normal_stress=8.0,
        trough=3.06,
        drop=0.68,
        recurrence=9.7,
        cv=0.1,
        drop_duration=(0.5, 0.8),
        rollover=0.3,
        small_every=20,
        small_fraction=0.2,
        noise=1e-3,
        drift=2e-4,
        wave=(0.02, 150.0),
        junk_normal=True,
        seed=11,
    ),
    # the catalogued statistics of the PSU glass-bead record at 8 MPa and 5.81 µm/s (issue 16,
    # data/paper_claims.toml group psu-glass-beads-8mpa): recurrence 9.66 s (sd 0.99), stress
    # drop 0.68 MPa, mu 0.445 at the peak and 0.360 at the trough, no small events
    "glass_beads_catalogued": Shape(
        name="glass_beads_catalogued",
        duration=300.0,
        rate_hz=10.0,
        source_hz=100.0,
        normal_stress=8.0,
        trough=2.88,
        drop=0.68,
        recurrence=9.66,
        cv=0.1,
        drop_duration=(0.5, 0.8),
        rollover=0.3,
        noise=1e-3,
        wave=(0.02, 150.0),
        junk_normal=True,
        velocity=5.81,
        seed=21,
    ),
    "quartz_slow": Shape(
        name="quartz_slow",
        duration=300.0,
        rate_hz=10.0,
        normal_stress=10.0,
        trough=5.72,
        drop=0.15,
        recurrence=6.4,
        cv=0.1,
        drop_duration=(1.3, 1.7),
        rollover=0.2,
        noise=2e-4,
        drift=-1e-4,
        wave=(0.01, 120.0),
        junk_normal=True,
        seed=12,
    ),
    "fast": Shape(
        name="fast",
        duration=20.0,
        rate_hz=10_000.0,
        normal_stress=5.0,
        trough=2.6,
        drop=0.4,
        recurrence=1.6,
        cv=0.2,
        drop_duration=(1e-3, 3e-3),
        rollover=0.3,
        small_every=3,
        small_fraction=0.25,
        noise=1e-3,
        drift=1e-3,
        wave=(0.01, 7.0),
        seed=13,
    ),
    "slow": Shape(
        name="slow",
        duration=60.0,
        rate_hz=100.0,
        normal_stress=10.0,
        trough=6.0,
        drop=0.15,
        recurrence=5.0,
        cv=0.3,
        drop_duration=(1.0, 2.0),
        rollover=0.2,
        noise=1e-4,
        drift=5e-4,
        wave=(0.01, 40.0),
        seed=14,
    ),
    "large_noisy": Shape(
        name="large_noisy",
        duration=30.0,
        rate_hz=1000.0,
        normal_stress=8.0,
        trough=2.5,
        drop=1.0,
        recurrence=2.5,
        cv=0.15,
        drop_duration=(5e-3, 2e-2),
        rollover=0.4,
        noise=1e-2,
        seed=15,
    ),
    "stepped": Shape(
        name="stepped",
        duration=120.0,
        rate_hz=100.0,
        source_hz=1000.0,
        normal_stress=6.0,
        trough=3.0,
        drop=0.3,
        recurrence=4.0,
        cv=0.15,
        drop_duration=(0.02, 0.05),
        rollover=0.3,
        small_every=4,
        noise=5e-4,
        drift=1e-4,
        velocity_step=(40.0, 2.0),
        normal_step=(80.0, 9.0, 1.0),
        seed=16,
    ),
}
for _rate in (1000.0, 100.0, 10.0):
    _s = decimated(SHAPES["fast"], _rate)
    SHAPES[f"fast_{_rate:g}hz"] = dataclasses.replace(_s, name=f"fast_{_rate:g}hz")
