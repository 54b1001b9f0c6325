#!/usr/bin/env python3
"""Calibrates ligaments' reference strains against the passive ROM and laxity targets.

The rerunnable procedure of issue 20: the ligaments' stiffnesses stay as published (Regan 1991
in the sample); their reference strains (the strain at the spec's pose, which sets the slack
length) are searched so the equilibrium model's passive sweep and 7 N laxity test come as near
the targets as they can. Each evaluation runs `arthro simulate --model equilibrium` twice (the
passive sweep, the laxity protocol at 7 N, or at the loads --loads-N gives) with the strains set
by --set, and
`arthro analyze` on each. The residuals, each scaled by its tolerance:

  ROM extension   (extension - 0) / 5 deg          target 0 +- 5 deg
  ROM flexion     (flexion - 140) / 5 deg          target 140 +- 5 deg
  laxity at 90    (laxity_90 - 2.7) / 1.5 deg      normal 2.7 +- 1.5 deg under 7 N
  30 over 90      max(0, laxity_90 - laxity_30) / 0.5 deg   wider at 30 deg
  valgus range    max(0, range - 10) / 2 deg       at most 10 deg
  COR path        max(0, range - 3) / 1 mm         at most 3 mm (helical axes, sagittal)
  axis rotation   max(0, rotation - 6) / 3 deg     at most 6 deg (Bottlang 2000: 2.6-5.7 deg);
                                                   in the cost only with --axis-rotation

and the cost is the sum of their squares. A run that dislocates (the spec's
joint.max_displacement_mm tripped) is run again with the guard at --guard-mm and costs 1000 plus
the sum of its residuals' squares plus the square of how far its runs passed the guard [mm]
(summed over the runs, from simulate's report): a strain that holds costs less than one that
does not (unless its own squares sum past 1000), and among those that do not the search still
sees which way the joint comes back into its seat. A run that fails otherwise costs 2000. The
search is a compass search over the strains (step 0.04, halved to 0.005, within -0.4 to 0.08:
published knee models' reference strains lie between about -0.25, slack, and +0.08, Blankevoort
1991; the elbow's posterior medial collateral is slack by design), from the spec's own strains.
The equilibrium model is deterministic, so a rerun with the same arguments gives the same
history. Plain Python 3, no third-party modules.

usage: calibrate_ligaments.py [--arthro BIN] [--spec JOINT.yaml] [--evaluations N]
                              [--out DIR] [--axis-rotation] [--guard-mm MM]
                              [--loads-N F ...] [LIGAMENT ...]
--loads-N adds laxity loads the joint must also hold (e.g. 15: the spec's protocol's second
load); a dislocation under any of them costs as above, their angles are not residuals.
Without LIGAMENT: the collateral bundles and the capsule's parts the spec has.
Writes DIR/history.csv (one row per evaluation: strains, residuals, cost) and prints the best
strains with their residuals, as the lines to put in the spec.
"""
import argparse
import csv
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_LIGAMENTS = ["anterior_medial_collateral", "posterior_medial_collateral", "radial_collateral",
                     "lateral_ulnar_collateral", "anterior_capsule", "anterior_capsule_lateral"]
BOUNDS = (-0.4, 0.08)
RESIDUALS = ["rom_extension", "rom_flexion", "laxity_90", "wider_at_30", "valgus_range", "cor_path", "axis_rotation"]


def spec_strains(spec, names, required=True):
    """The reference strains the spec gives the named ligaments (a minimal reader of its YAML);
    with required=False those it does not have are left out."""
    strains, current = {}, None
    with open(spec) as f:
        for line in f:
            text = line.split("#")[0].strip()
            if text.startswith("- name:"):
                current = text.split(":", 1)[1].strip()
            elif text.startswith("reference_strain:") and current in names:
                strains[current] = float(text.split(":", 1)[1])
    missing = [n for n in names if n not in strains]
    if missing and required:
        sys.exit("calibrate_ligaments: %s: no reference_strain for %s" % (spec, ", ".join(missing)))
    return strains


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    return p.returncode, (p.stderr or p.stdout).strip()


def evaluate(args, strains, scratch):
    sets = []
    for name, value in strains.items():
        sets += ["--set", "ligaments.%s.reference_strain=%.6g" % (name, value)]
    reports = {}
    dislocated = []
    beyond_mm = 0.0
    loads = "[%s]" % ",".join("%g" % f for f in sorted(set([7.0] + args.loads_N)))
    for protocol, extra in [("flexion-passive", []), ("laxity", ["--set", "protocols.laxity.loads_N=" + loads])]:
        rec = os.path.join(scratch, protocol)
        cmd = [args.arthro, "simulate", args.spec, "--model", "equilibrium", "--protocol", protocol, "--out", rec, "-q"] + sets + extra
        code, err = run(cmd)
        limit = re.search(r"limit joint\.max_displacement_mm = ([0-9.eE+-]+)", err) if code != 0 else None
        if limit:
            # Measured past the spec's guard, so the search sees how far from holding it is: by how
            # much each run passed the guard (simulate's report) and the residuals.
            dislocated.append(err.splitlines()[-1])
            code, err = run(cmd + ["--set", "joint.max_displacement_mm=%g" % args.guard_mm, "--json", rec + ".sim.json"])
            if code == 0:
                with open(rec + ".sim.json") as f:
                    for r in json.load(f)["runs"]:
                        beyond_mm += max(0.0, r["max_displacement_mm"] - float(limit.group(1)))
        if code != 0:
            return None, err.splitlines()[-1] if err else "exit %d" % code
        code, err = run([args.arthro, "analyze", rec, "--json", rec + ".json", "--no-plots", "-q"])
        if code != 0:
            return None, err
        with open(rec + ".json") as f:
            reports[protocol] = json.load(f)
        subprocess.run(["rm", "-rf", rec])
    sweep, lax = reports["flexion-passive"], reports["laxity"]["laxity_deg"].get("load_7N", {})
    l30, l90 = lax.get("at_30_deg"), lax.get("at_90_deg")
    if l30 is None or l90 is None:
        return None, "the laxity sweeps do not reach 30 and 90 deg"
    r = [(sweep["rom_deg"]["extension"] - 0.0) / 5.0,
         (sweep["rom_deg"]["flexion"] - 140.0) / 5.0,
         (l90 - 2.7) / 1.5,
         max(0.0, l90 - l30) / 0.5,
         max(0.0, sweep["valgus_varus_range_deg"] - 10.0) / 2.0,
         max(0.0, sweep["cor_path_range_mm"] - 3.0) / 1.0,
         max(0.0, sweep["flexion_axis_rotation_deg"] - 6.0) / 3.0]
    measured = {"extension_deg": sweep["rom_deg"]["extension"], "flexion_deg": sweep["rom_deg"]["flexion"],
                "laxity_30_deg": l30, "laxity_90_deg": l90, "valgus_range_deg": sweep["valgus_varus_range_deg"],
                "cor_path_range_mm": sweep["cor_path_range_mm"], "axis_rotation_deg": sweep["flexion_axis_rotation_deg"]}
    if dislocated:
        measured["dislocated"] = dislocated
        measured["beyond_guard_mm"] = round(beyond_mm, 3)
    return (r, measured), None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arthro", default=os.path.join(ROOT, "build", "pipeline", "arthro"))
    ap.add_argument("--spec", default=os.path.join(ROOT, "samples", "elbow", "joint.yaml"))
    ap.add_argument("--evaluations", type=int, default=40)
    ap.add_argument("--out", default=None)
    ap.add_argument("--axis-rotation", action="store_true",
                    help="count the flexion axis' rotation beyond 6 deg in the cost (reported either way)")
    ap.add_argument("--guard-mm", type=float, default=100.0,
                    help="joint.max_displacement_mm for rerunning a run that dislocates (default 100)")
    ap.add_argument("--loads-N", type=float, nargs="+", default=[], metavar="F",
                    help="laxity loads besides 7 N the joint must hold without dislocating")
    ap.add_argument("ligaments", nargs="*", default=None)
    args = ap.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="calibrate_")
    os.makedirs(out, exist_ok=True)
    x = spec_strains(args.spec, args.ligaments or DEFAULT_LIGAMENTS, required=bool(args.ligaments))
    names = [n for n in (args.ligaments or DEFAULT_LIGAMENTS) if n in x]
    history = []
    scratch = tempfile.mkdtemp(prefix="calibrate_runs_")

    seen = {}

    def cost_of(strains):
        # The compass search steps back onto points it has measured: those are not run again.
        key = tuple(round(strains[n], 9) for n in names)
        if key in seen:
            return seen[key]
        result, error = evaluate(args, strains, scratch)
        row = dict(strains)
        if result is None:
            row.update({k: "" for k in RESIDUALS}, cost=2000.0, note=error)
        else:
            r, measured = result
            counted = r if args.axis_rotation else r[:-1]
            cost = sum(v * v for v in counted)
            if "dislocated" in measured:
                cost += 1000.0 + measured["beyond_guard_mm"] ** 2
            row.update(dict(zip(RESIDUALS, ("%.4f" % v for v in r))), cost=cost, note=json.dumps(measured))
        history.append(row)
        print("%3d cost %8.3f  %s  %s" % (len(history), row["cost"], " ".join("%s=%.4f" % (n[:12], strains[n]) for n in names), row["note"]), flush=True)
        seen[key] = row["cost"]
        return row["cost"]

    best = cost_of(x)
    step = 0.04
    while step >= 0.005 and len(history) < args.evaluations:
        moved = False
        for n in names:
            for sign in (1, -1):
                if len(history) >= args.evaluations:
                    break
                y = dict(x)
                y[n] = min(BOUNDS[1], max(BOUNDS[0], x[n] + sign * step))
                if y[n] == x[n]:
                    continue
                c = cost_of(y)
                if c < best:
                    best, x, moved = c, y, True
                    break
        if not moved:
            step /= 2
    with open(os.path.join(out, "history.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=names + RESIDUALS + ["cost", "note"])
        w.writeheader()
        w.writerows(history)
    start, final = history[0], min(history, key=lambda row: row["cost"])
    print("\nstart cost %.3f, best cost %.3f after %d evaluations (history: %s)" % (start["cost"], final["cost"], len(history), os.path.join(out, "history.csv")))
    print("residuals (scaled by tolerance): " + ", ".join("%s %s" % (k, final[k]) for k in RESIDUALS) +
          ("" if args.axis_rotation else " (axis_rotation not in the cost)"))
    print("measured: " + final["note"])
    for n in names:
        print("  %s: reference_strain: %.4f   (spec: %.4f)" % (n, final[n], start[n]))


if __name__ == "__main__":
    main()
