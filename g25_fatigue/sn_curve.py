"""DNV-RP-C203 S-N curves and user-defined Basquin curves; Palmgren-Miner damage.

The detail classes B1 ... W3 are those of DNV-RP-C203 *Fatigue design of offshore steel
structures*, edition April 2016 (DNVGL-RP-C203), Table 2-1 (in air), Table 2-2 (in seawater
with cathodic protection) and Table 2-4 (in seawater for free corrosion); the 2019/2021
editions print the same values. The standard writes each segment as

    log N = log a - m log(S (t / t_ref)^k)                          (RP-C203 eq. 2.4.3)

with the stress range S in MPa. This module takes and returns stress ranges in Pa and
converts internally, so ``a`` keeps the value the standard prints.

An S-N curve is named as ``docs/INTERFACE.md`` says:

* ``B1`` ... ``W3``, optionally followed by ``:air`` (the default), ``:seawater-cp`` or
  ``:free-corrosion``;
* ``m=4,log_a=15.117``: a one-slope Basquin curve N = a / S^m (thesis eq. 5.5, Table 5.1);
* ``m1=4,log_a1=15.117,m2=5,log_a2=17.146``: a two-slope Basquin curve (an extension of the
  contract); the knee is where the two lines meet.

Damage is the Palmgren-Miner sum D = DFF * sum(n_i / N_i) (thesis eq. 5.4, RP-C203 eq.
2.2.1 with the design fatigue factor of RP-C203 2.1.2 applied to the damage), so D = 1 is the
design limit.
"""
from dataclasses import asdict, dataclass
import math

import numba
import numpy as np

PA_PER_MPA = 1e6
REFERENCE_THICKNESS_M = 0.025
"""t_ref of RP-C203 eq. 2.4.3 for welded connections other than tubular joints (m)."""

ENVIRONMENTS = ('air', 'seawater-cp', 'free-corrosion')
KNEE_CYCLES = {'air': 1e7, 'seawater-cp': 1e6}
"""N at the change of slope: 1e7 in air (Table 2-1), 1e6 in seawater with CP (Table 2-2)."""

# class: (m1, log a1 air, log a2 air, thickness exponent k)          RP-C203 (2016) Table 2-1
# m2 = 5 for every class. Table 2-2 (seawater with CP) has the same m1, m2, log a2 and k;
# only log a1 differs.
_TABLE_2_1 = {
    'B1': (4.0, 15.117, 17.146, 0.00),
    'B2': (4.0, 14.885, 16.856, 0.00),
    'C': (3.0, 12.592, 16.320, 0.05),
    'C1': (3.0, 12.449, 16.081, 0.10),
    'C2': (3.0, 12.301, 15.835, 0.15),
    'D': (3.0, 12.164, 15.606, 0.20),
    'E': (3.0, 12.010, 15.350, 0.20),
    'F': (3.0, 11.855, 15.091, 0.25),
    'F1': (3.0, 11.699, 14.832, 0.25),
    'F3': (3.0, 11.546, 14.576, 0.25),
    'G': (3.0, 11.398, 14.330, 0.25),
    'W1': (3.0, 11.261, 14.101, 0.25),
    'W2': (3.0, 11.107, 13.845, 0.25),
    'W3': (3.0, 10.970, 13.617, 0.25),
}
# class: log a1 for N <= 1e6 in seawater with cathodic protection     RP-C203 (2016) Table 2-2
_TABLE_2_2_LOG_A1 = {
    'B1': 14.917, 'B2': 14.685, 'C': 12.192, 'C1': 12.049, 'C2': 11.901, 'D': 11.764,
    'E': 11.610, 'F': 11.455, 'F1': 11.299, 'F3': 11.146, 'G': 10.998, 'W1': 10.861,
    'W2': 10.707, 'W3': 10.570,
}
# class: (log a, thickness exponent k) in free corrosion              RP-C203 (2016) Table 2-4
# One slope m = 3 for every class, B1 and B2 included. The exponents are not those of Table
# 2-1: C and C1 keep k = 0.15 here (Table 2-1 has 0.05 and 0.10).
_TABLE_2_4 = {
    'B1': (12.436, 0.00), 'B2': (12.262, 0.00), 'C': (12.115, 0.15), 'C1': (11.972, 0.15),
    'C2': (11.824, 0.15), 'D': (11.687, 0.20), 'E': (11.533, 0.20), 'F': (11.378, 0.25),
    'F1': (11.222, 0.25), 'F3': (11.068, 0.25), 'G': (10.921, 0.25), 'W1': (10.784, 0.25),
    'W2': (10.630, 0.25), 'W3': (10.493, 0.25),
}
FREE_CORROSION_SLOPE = 3.0
"""m of every one-slope curve of Table 2-4."""
DETAIL_CLASSES = tuple(_TABLE_2_1)
SECOND_SLOPE = 5.0
"""m2 of every bilinear curve of Tables 2-1 and 2-2."""


@dataclass(frozen=True)
class SNCurve:
    """A one- or two-segment S-N curve with its design corrections.

    Attributes
    ----------
    name : str
        The curve's name as docs/INTERFACE.md spells it (``'B1:air'``, ``'m=4,log_a=15.117'``).
    m1, log_a1 : float
        Negative inverse slope and log10 intercept (S in MPa) for N <= ``knee_cycles``.
    m2, log_a2 : float or None
        The same for N > ``knee_cycles``; None for a one-slope curve.
    knee_cycles : float or None
        N at the change of slope; None for a one-slope curve.
    thickness_exponent : float
        k of RP-C203 eq. 2.4.3.
    thickness_m : float
        Plate thickness t (m); below t_ref = 25 mm no correction is made (RP-C203 2.4.3).
    stress_concentration_factor : float
        SCF multiplying the nominal stress range (RP-C203 2.3).
    design_fatigue_factor : float
        DFF multiplying the damage (RP-C203 2.1.2).
    """

    name: str
    m1: float
    log_a1: float
    m2: float | None = None
    log_a2: float | None = None
    knee_cycles: float | None = None
    thickness_exponent: float = 0.0
    thickness_m: float = REFERENCE_THICKNESS_M
    stress_concentration_factor: float = 1.0
    design_fatigue_factor: float = 1.0

    def __post_init__(self):
        numbers = (self.m1, self.log_a1, self.thickness_exponent, self.thickness_m,
                   self.stress_concentration_factor, self.design_fatigue_factor)
        if not all(math.isfinite(v) for v in numbers):
            raise ValueError(f'S-N curve {self.name!r}: parameters must be finite')
        if self.m1 <= 0 or self.thickness_m <= 0 or self.stress_concentration_factor <= 0 \
                or self.design_fatigue_factor <= 0:
            raise ValueError(f'S-N curve {self.name!r}: m, thickness, SCF and DFF must be > 0')
        two_slope = (self.m2, self.log_a2, self.knee_cycles)
        if any(v is None for v in two_slope) and any(v is not None for v in two_slope):
            raise ValueError(f'S-N curve {self.name!r}: give m2, log_a2 and the knee together')
        if self.m2 is not None and not (math.isfinite(self.m2) and self.m2 > 0
                                        and math.isfinite(self.log_a2)
                                        and math.isfinite(self.knee_cycles)
                                        and self.knee_cycles > 0):
            raise ValueError(f'S-N curve {self.name!r}: m2, log_a2 and the knee must be finite'
                             ' and positive')

    @property
    def stress_factor(self):
        """SCF * (t / t_ref)^k, the factor on the nominal stress range (RP-C203 eq. 2.4.3)."""
        ratio = max(self.thickness_m / REFERENCE_THICKNESS_M, 1.0)
        return self.stress_concentration_factor * ratio ** self.thickness_exponent

    def cycles_to_failure(self, stress_range_pa):
        """Endurance N(S) of the curve, RP-C203 eq. 2.4.3 segment by segment.

        Parameters
        ----------
        stress_range_pa : array_like
            Nominal stress ranges (Pa), before SCF and thickness correction.

        Returns
        -------
        ndarray
            Cycles to failure (inf at S = 0). The design fatigue factor is not applied here.
        """
        divisor, s_knee, m1, a1, m2, a2, _ = self.kernel_parameters
        s_mpa = np.asarray(stress_range_pa, dtype=float) / divisor
        with np.errstate(divide='ignore'):
            return np.where(s_mpa >= s_knee, a1 / s_mpa ** m1, a2 / s_mpa ** m2)

    def stress_range_at(self, cycles):
        """Inverse of :meth:`cycles_to_failure`: the nominal stress range (Pa) for N cycles."""
        n = np.asarray(cycles, dtype=float)
        log_s = (self.log_a1 - np.log10(n)) / self.m1
        if self.knee_cycles is not None:
            log_s = np.where(n > self.knee_cycles, (self.log_a2 - np.log10(n)) / self.m2, log_s)
        return 10.0 ** log_s * PA_PER_MPA / self.stress_factor

    def damage(self, stress_range_pa, counts):
        """Palmgren-Miner damage D = DFF * sum(n_i S_i^m / a) (thesis eq. 5.4, RP-C203 2.2.1).

        Parameters
        ----------
        stress_range_pa : ndarray of float64
            Nominal stress ranges (Pa).
        counts : ndarray of float64
            Cycles at each range (1.0 for a full cycle, 0.5 for a half cycle).

        Returns
        -------
        float
            The dimensionless damage sum.
        """
        ranges = np.asarray(stress_range_pa, dtype=np.float64)
        n = np.asarray(counts, dtype=np.float64)
        if ranges.shape != n.shape or ranges.ndim != 1:
            raise ValueError('stress ranges and counts must be 1-D arrays of equal length')
        return miner_sum(ranges, n, *self.kernel_parameters)

    @property
    def kernel_parameters(self):
        """(divisor, S_knee, m1, a1, m2, a2, dff) as :func:`miner_sum` takes them (S in MPa)."""
        divisor = PA_PER_MPA / self.stress_factor
        if self.knee_cycles is None:
            return (divisor, 0.0, self.m1, 10.0 ** self.log_a1, self.m1, 10.0 ** self.log_a1,
                    self.design_fatigue_factor)
        return (divisor, knee_stress_range_mpa(self.m1, self.log_a1, self.knee_cycles),
                self.m1, 10.0 ** self.log_a1, self.m2, 10.0 ** self.log_a2,
                self.design_fatigue_factor)

    def to_dict(self):
        """The curve as a plain dict (for the persisted state); :func:`curve_from_dict` inverts."""
        return asdict(self)


def curve_from_dict(data):
    """Rebuild an :class:`SNCurve` from :meth:`SNCurve.to_dict` output."""
    return SNCurve(**data)


def knee_stress_range_mpa(m1, log_a1, knee_cycles):
    """Stress range (MPa) at which the first segment reaches the knee: (a1 / N_knee)^(1/m1)."""
    return 10.0 ** ((log_a1 - math.log10(knee_cycles)) / m1)


@numba.njit(cache=True)
def miner_sum(ranges, counts, divisor, s_knee, m1, a1, m2, a2, dff):
    """DFF * sum(n S^m / a) over cycles, S = range / divisor in MPa (thesis eq. 5.4).

    The first segment (m1, a1) applies for S >= s_knee, the second (m2, a2) below it; for a
    one-slope curve pass s_knee = 0.
    """
    total = 0.0
    for i in range(ranges.size):
        s = ranges[i] / divisor
        if s >= s_knee:
            total += counts[i] * s ** m1 / a1
        else:
            total += counts[i] * s ** m2 / a2
    return dff * total


def dnv_curve(detail_class, environment='air', thickness_m=REFERENCE_THICKNESS_M,
              stress_concentration_factor=1.0, design_fatigue_factor=1.0):
    """The DNV-RP-C203 (2016) curve of a detail class in an environment.

    Parameters
    ----------
    detail_class : str
        ``'B1'`` ... ``'W3'``.
    environment : str
        ``'air'`` (Table 2-1, m1 / m2 = 5 with the knee at 1e7), ``'seawater-cp'`` (Table
        2-2, knee at 1e6) or ``'free-corrosion'`` (Table 2-4, one slope m = 3 for every
        class, B1 and B2 included, with its own thickness exponents).
    thickness_m, stress_concentration_factor, design_fatigue_factor : float
        As the :class:`SNCurve` attributes.
    """
    if detail_class not in _TABLE_2_1:
        raise ValueError(f'unknown DNV-RP-C203 detail class {detail_class!r}; '
                         f'one of {", ".join(DETAIL_CLASSES)}')
    if environment not in ENVIRONMENTS:
        raise ValueError(f'unknown environment {environment!r}; one of {", ".join(ENVIRONMENTS)}')
    corrections = dict(thickness_m=thickness_m,
                       stress_concentration_factor=stress_concentration_factor,
                       design_fatigue_factor=design_fatigue_factor)
    name = f'{detail_class}:{environment}'
    if environment == 'free-corrosion':
        log_a, k = _TABLE_2_4[detail_class]
        return SNCurve(name, FREE_CORROSION_SLOPE, log_a, thickness_exponent=k, **corrections)
    m1, log_a1_air, log_a2, k = _TABLE_2_1[detail_class]
    log_a1 = log_a1_air if environment == 'air' else _TABLE_2_2_LOG_A1[detail_class]
    return SNCurve(name, m1, log_a1, SECOND_SLOPE, log_a2, KNEE_CYCLES[environment],
                   thickness_exponent=k, **corrections)


def basquin_curve(m1, log_a1, m2=None, log_a2=None, **corrections):
    """A user-defined Basquin curve N = a / S^m (thesis eq. 5.5), one or two slopes.

    With two slopes the knee is where the lines meet, log S = (log a2 - log a1) / (m2 - m1).
    ``corrections`` are the :class:`SNCurve` keyword attributes (thickness, SCF, DFF).
    """
    if m2 is None:
        return SNCurve(f'm={m1:.15g},log_a={log_a1:.15g}', m1, log_a1, **corrections)
    if m2 == m1:
        raise ValueError('a two-slope curve needs m2 != m1')
    log_s_knee = (log_a2 - log_a1) / (m2 - m1)
    knee = 10.0 ** (log_a1 - m1 * log_s_knee)
    name = f'm1={m1:.15g},log_a1={log_a1:.15g},m2={m2:.15g},log_a2={log_a2:.15g}'
    return SNCurve(name, m1, log_a1, m2, log_a2, knee, **corrections)


def parse_sn_curve(name, **corrections):
    """The S-N curve a docs/INTERFACE.md name denotes.

    Parameters
    ----------
    name : str
        ``B1`` ... ``W3`` with an optional ``:air`` (default), ``:seawater-cp`` or
        ``:free-corrosion``; or ``m=4,log_a=15.117``; or
        ``m1=4,log_a1=15.117,m2=5,log_a2=17.146``.
    corrections
        ``thickness_m``, ``stress_concentration_factor``, ``design_fatigue_factor``.

    Raises
    ------
    ValueError
        If the name is none of these forms; the message quotes the name.
    """
    try:
        return _parse(name.strip(), corrections)
    except ValueError as exc:
        raise ValueError(f'S-N curve {name!r}: {exc}') from None


def _parse(text, corrections):
    if '=' not in text:
        detail_class, _, environment = text.partition(':')
        return dnv_curve(detail_class, environment or 'air', **corrections)
    fields = {}
    for item in text.split(','):
        key, sep, value = item.partition('=')
        try:
            fields[key.strip()] = float(value)
        except ValueError:
            sep = ''
        if not sep:
            raise ValueError(f'{item!r} is not key=number')
    if fields.keys() == {'m', 'log_a'}:
        return basquin_curve(fields['m'], fields['log_a'], **corrections)
    if fields.keys() == {'m1', 'log_a1', 'm2', 'log_a2'}:
        return basquin_curve(fields['m1'], fields['log_a1'], fields['m2'], fields['log_a2'],
                             **corrections)
    raise ValueError('give m and log_a, or m1, log_a1, m2 and log_a2')
