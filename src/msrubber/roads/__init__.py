"""Road profiles: the bump of Eq. (48), ISO 8608 random roads by the FFT method (Eq. 49), and
profiles read from CSV (:mod:`~msrubber.roads.profiles`); the classification of a measured profile
(:mod:`~msrubber.roads.classify`). Every profile is a :class:`RoadProfile`: elevation [m] on a uniform
time grid. Each random profile takes an explicit seed.
"""

from .profiles import (
    RoadProfile,
    bump_road,
    random_road,
    random_road_pair,
    track_coherence,
    road_from_csv,
    read_profile_csv,
    detrend_grade,
    ISO8608_CLASSES,
    ISO8608_N0,
    iso8608_gq,
    iso8608_class,
    road_psd,
)

__all__ = ["RoadProfile", "bump_road", "random_road", "random_road_pair", "track_coherence", "road_from_csv",
           "read_profile_csv", "detrend_grade", "ISO8608_CLASSES", "ISO8608_N0", "iso8608_gq", "iso8608_class",
           "road_psd"]
