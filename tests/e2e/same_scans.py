"""same_scans.py CONVERTED SENSOR_DIR: the scan_*.pcd that `lidar convert` wrote are the
dataset sensor's data/*.pcd (in time order), byte for byte; prints the count."""
import glob
import os
import sys

converted = sorted(glob.glob(os.path.join(sys.argv[1], "scan_*.pcd")))
dataset = sorted(glob.glob(os.path.join(sys.argv[2], "data", "*.pcd")), key=lambda f: int(os.path.basename(f).split(".")[0]))
same = sum(open(a, "rb").read() == open(b, "rb").read() for a, b in zip(converted, dataset))
print(f"  {len(converted)} converted, {len(dataset)} in the dataset, {same} identical")
sys.exit(0 if dataset and len(converted) == len(dataset) == same else 1)
