# rotate_cam.py RIG_IN RIG_OUT CAMERA ARCMIN: a rig file with CAMERA turned by ARCMIN about its own y
# axis (T_rig_cam right-multiplied: its image moves sideways), every other line as it was.
import math, re, sys
src, dst, cam, arcmin = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
a = math.radians(arcmin / 60)
R = [[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]]
out = []
for line in open(src):
    m = re.match(r"(\s*T_rig_%s: \[)(.*)(\]\s*)$" % re.escape(cam), line)
    if m:
        T = [float(v) for v in m.group(2).split(",")]
        M = [T[0:4], T[4:8], T[8:12]]
        N = [[sum(M[i][k] * R[k][j] for k in range(3)) for j in range(3)] + [M[i][3]] for i in range(3)]
        line = m.group(1) + ", ".join(repr(v) for row in N for v in row) + ", 0, 0, 0, 1" + m.group(3)
    out.append(line)
open(dst, "w").write("".join(out))
