#!/usr/bin/env python3
"""rig_within.py EST.json CMP.json FACTOR: every estimate of `calibrate rig --json` (EST) within
FACTOR of its own reported std of the rig that `rig compare --json` (CMP) measured it against
(the truth, or another calibration). Prints a line per estimate; exit 1 if one is not."""
import json, math, sys

est, cmp, factor = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), float(sys.argv[3])
norm = lambda v: math.sqrt(sum(x * x for x in v))
ok = True


def within(name, diff, sd, unit):
    global ok
    good = diff < factor * sd
    print(f"  {name}: {diff:.4f} {unit} from the reference, {factor:g} sd {factor * sd:.4f} {unit}: {'ok' if good else 'FAIL'}")
    ok &= good


for cam, c in est["cameras"].items():
    if cam in cmp and c.get("joint"):
        within(cam + " rotation", cmp[cam]["rot_deg"], norm(c["joint"]["std"]["rot_deg"]), "deg")
        within(cam + " translation", cmp[cam]["trans_mm"], norm(c["joint"]["std"]["t_mm"]), "mm")
within("lidar0 rotation", cmp["lidar0"]["rot_deg"], norm(est["lidar_cam"]["std"]["rot_deg"]), "deg")
within("lidar0 translation", cmp["lidar0"]["trans_mm"], norm(est["lidar_cam"]["std"]["t_mm"]), "mm")
within("range0 direction", cmp["range0"]["rot_deg"], est["lrf_cam"]["direction_std_deg"], "deg")
within("range0 origin", cmp["range0"]["trans_mm"], norm(est["lrf_cam"]["origin_std_mm"]), "mm")
within("imu0 rotation", cmp["imu0"]["rot_deg"], norm(est["cam_imu"]["optimal_std_deg"]), "deg")
sys.exit(0 if ok else 1)
