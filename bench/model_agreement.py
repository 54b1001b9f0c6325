#!/usr/bin/env python3
"""How far the dynamic model's poses are from the equilibrium model's over a passive sweep.

Reads two recordings of the same joint's flexion-passive protocol: an equilibrium one and a
dynamic one swept slowly, so that it is nearly at rest. On the rising half of each sweep, at
every STEP degrees of flexion both reach, it interpolates each moving bone's pose linearly in
flexion and prints how far apart the two models put it: the distal bone's joint centre and every
other moving bone's origin [mm], each bone's orientation [deg], and the Grood-Suntay valgus and
internal rotation [deg]; beside them the equilibrium pose's smallest Hessian eigenvalue (near
zero: the pose is not unique there). Plain Python 3, no third-party modules.

usage: model_agreement.py EQ_DIR DYN_DIR [STEP_DEG]
"""
import bisect
import csv
import json
import math
import sys


def quat_matrix(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def tr(a):
    return [list(r) for r in zip(*a)]


def apply(R, t, p):
    return [sum(R[i][k] * p[k] for k in range(3)) + t[i] for i in range(3)]


def rotation_angle_deg(a, b):
    """Angle of the rotation taking orientation a to b."""
    c = (sum(a[i][j] * b[i][j] for i in range(3) for j in range(3)) - 1) / 2
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def load(run_dir):
    with open(f"{run_dir}/recording.json") as f:
        rec = json.load(f)
    fr = rec["frames"]
    R_PA = [fr["X_PA"]["rotation_row_major"][3 * i:3 * i + 3] for i in range(3)]
    R_DF = [fr["X_DF"]["rotation_row_major"][3 * i:3 * i + 3] for i in range(3)]
    c_D = fr["p_D_centre_m"]
    side = 1.0 if rec.get("side", "right") == "right" else -1.0
    roles = rec["roles"]
    run = next(r for r in rec["runs"] if r["name"] == "flexion")
    with open(f"{run_dir}/{run['file']}") as f:
        rows = list(csv.DictReader(f))
    eig = run.get("equilibrium", {}).get("min_hessian_eigenvalue", [math.nan] * len(rows))
    bodies = [c[:-4] for c in rows[0] if c.endswith("_x_m")]
    first = rows[0]
    # The bones that move (the proximal bone and the bulk stay put).
    moving = [b for b in bodies if any(row[f"{b}_{k}"] != first[f"{b}_{k}"] for row in rows for k in ("x_m", "qw"))]
    settled = run.get("settle_end_s", 0.0)

    def pose(row, b):
        R = quat_matrix(*(float(row[f"{b}_q{k}"]) for k in "wxyz"))
        return R, [float(row[f"{b}_{k}_m"]) for k in "xyz"]

    out = {"moving": moving, "distal": roles["distal"], "flexion": [], "frames": []}
    last = -math.inf
    for i, row in enumerate(rows):
        if float(row["time_s"]) < settled - 1e-9:
            continue
        R_WP, _ = pose(row, roles["proximal"])
        R_WD, _ = pose(row, roles["distal"])
        R = mul(tr(mul(R_WP, R_PA)), mul(R_WD, R_DF))
        b = math.asin(max(-1.0, min(1.0, R[2][1])))
        flexion = math.degrees(math.atan2(-R[0][1], R[1][1]))
        if flexion < last - 10.0:  # well past the turning point: the rising half is done
            break
        if flexion <= last:  # keep only new highs (a slow sweep jitters at the start)
            continue
        last = flexion
        frame = {"valgus": -side * math.degrees(b), "internal": side * math.degrees(math.atan2(-R[2][0], R[2][2])), "eig": eig[i], "bones": {}}
        for m in moving:
            Rm, t = pose(row, m)
            p = apply(Rm, t, c_D) if m == roles["distal"] else t
            frame["bones"][m] = (Rm, [v * 1e3 for v in p])
        out["flexion"].append(flexion)
        out["frames"].append(frame)
    return out


def at(run, f):
    """The two frames around flexion f and the weight of the second."""
    k = bisect.bisect_left(run["flexion"], f)
    if k == 0 or k == len(run["flexion"]):
        return None
    t = (f - run["flexion"][k - 1]) / (run["flexion"][k] - run["flexion"][k - 1])
    return run["frames"][k - 1], run["frames"][k], t


def lerp(a, b, t):
    return a + t * (b - a)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    eq, dyn = load(sys.argv[1]), load(sys.argv[2])
    step = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
    moving = eq["moving"]
    cols = [f"{b}_mm" for b in moving] + [f"{b}_deg" for b in moving] + ["valgus_deg", "internal_deg"]
    print("flexion_deg " + " ".join(f"{c:>13}" for c in cols) + "  eq_min_eigenvalue")
    worst = [0.0] * len(cols)
    f = math.ceil(max(eq["flexion"][0], dyn["flexion"][0]) / step) * step
    top = min(eq["flexion"][-1], dyn["flexion"][-1])
    while f <= top:
        (e0, e1, te), (d0, d1, td) = at(eq, f), at(dyn, f)
        cells = []
        for b in moving:
            pe = [lerp(x, y, te) for x, y in zip(e0["bones"][b][1], e1["bones"][b][1])]
            pd = [lerp(x, y, td) for x, y in zip(d0["bones"][b][1], d1["bones"][b][1])]
            cells.append(math.dist(pe, pd))
        for b in moving:
            # Orientation: the nearer recorded frames (1 deg apart at most in a sweep's recording).
            Re = (e0 if te < 0.5 else e1)["bones"][b][0]
            Rd = (d0 if td < 0.5 else d1)["bones"][b][0]
            cells.append(rotation_angle_deg(Re, Rd))
        for key in ("valgus", "internal"):
            cells.append(abs(lerp(d0[key], d1[key], td) - lerp(e0[key], e1[key], te)))
        worst = [max(w, c) for w, c in zip(worst, cells)]
        print(f"{f:11.1f} " + " ".join(f"{c:13.3f}" for c in cells) + f"  {lerp(e0['eig'], e1['eig'], te):17.3g}")
        f += step
    print(f"{'max':>11} " + " ".join(f"{w:13.3f}" for w in worst))


if __name__ == "__main__":
    main()
