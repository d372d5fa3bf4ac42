"""The ROI's horizon against the truth of a simulated flight (tests only; imported by the e2e
scripts that run `pano` on a `simulate flight` dataset)."""
import math


def load_truth(flight_csv):
    """truth/flight.csv rows: t_ns, p_city_rig xyz, q_city_rig wxyz."""
    return [list(map(float, l.split(","))) for l in open(flight_csv) if not l.startswith("#")]


def horizon_err_deg(truth, frame):
    """Angle between the frame's `up_ref` and the true up of the rig at the nearest truth row:
    R_city_rig^T (0, 1, 0), the second row of R."""
    w, x, y, z = min(truth, key=lambda r: abs(r[0] - frame["t_ns"]))[4:8]
    up = [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)]
    c = sum(u * v for u, v in zip(up, frame["up_ref"]))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def accel_misalignment(device):
    """The largest off-diagonal of the simulated accelerometer's misalignment (imu_device.json)."""
    a = device["accel"]
    return max(abs(a["misalignment"][i][j] - (1 if i == j else 0)) for i in range(3) for j in range(3))
