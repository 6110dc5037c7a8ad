"""Statistics and Mohr-Coulomb helpers shared by the keel scripts (keel-stress-path.py,
keel-log-summary.py)."""
import math
import statistics

# Student's t, two-sided 95%, by degrees of freedom (the standard table).
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
        12: 2.179, 15: 2.131, 20: 2.086, 30: 2.042}


def mean_interval(values):
    """Mean and the half-width of its 95% interval (t; the next smaller tabled dof)."""
    m = statistics.mean(values)
    if len(values) < 2:
        return m, float("nan")
    dof = max(k for k in T975 if k <= len(values) - 1)
    return m, T975[dof] * statistics.stdev(values) / math.sqrt(len(values))


def passive(phi):
    """K_p = tan^2(45 deg + phi / 2), phi in degrees."""
    return math.tan(math.radians(45 + phi / 2)) ** 2
