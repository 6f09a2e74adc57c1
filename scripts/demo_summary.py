#!/usr/bin/env python3
"""Summary and plots of one deploy/demo.sh run (standard library only; plots by gnuplot).

Inputs: the simulator's ground truth (CSV, 1 kHz, with mono_ns), the learner's progress
(JSON lines, one per update), exo_monitor --json (every ServiceStatus) and the demo's marks
(name and CLOCK_MONOTONIC ns of each phase). Prints the summary and writes it to
OUT/summary.txt; writes OUT/demo_cost.png and OUT/demo_force.png when gnuplot is there.
"""
import argparse, csv, json, math, os, shutil, subprocess, sys


def load_marks(path):
    marks = {}
    if os.path.exists(path):
        for line in open(path):
            name, ns = line.split()
            marks[name] = int(ns)
    return marks


def force_windows(truth, marks):
    """RMS and peak cuff force per leg in the before/after windows; 1 s RMS series for the plot."""
    wins = {w: (marks.get(w + "_start"), marks.get(w + "_end")) for w in ("before", "after")}
    acc = {w: [[0.0, 0.0, 0] for _ in range(2)] for w in wins}
    series, bucket, bucket_t = [], [0.0, 0.0, 0], None
    if not os.path.exists(truth):
        return None, series
    with open(truth) as f:
        r = csv.reader(f)
        head = next(r)
        cols = [head.index("cuff_force_%s_n" % j) for j in
                ("right_hip", "right_knee", "left_hip", "left_knee")]
        mono = head.index("mono_ns")
        for row in r:
            try:
                t = int(row[mono])
                fs = [float(row[c]) for c in cols]
            except (ValueError, IndexError):
                continue
            for w, (a, b) in wins.items():
                if a is not None and b is not None and a <= t < b:
                    for leg in range(2):
                        sq = fs[2 * leg] ** 2 + fs[2 * leg + 1] ** 2
                        acc[w][leg][0] += sq / 2
                        acc[w][leg][1] = max(acc[w][leg][1], abs(fs[2 * leg]), abs(fs[2 * leg + 1]))
                        acc[w][leg][2] += 1
            if bucket_t is None:
                bucket_t = t
            if t - bucket_t >= 1_000_000_000:
                series.append((bucket_t, math.sqrt(bucket[0] / max(bucket[2], 1)),
                               math.sqrt(bucket[1] / max(bucket[2], 1))))
                bucket, bucket_t = [0.0, 0.0, 0], t
            bucket[0] += (fs[0] ** 2 + fs[1] ** 2) / 2
            bucket[1] += (fs[2] ** 2 + fs[3] ** 2) / 2
            bucket[2] += 1
    out = {}
    for w in wins:
        out[w] = [(math.sqrt(s / n) if n else float("nan"), p if n else float("nan"), n)
                  for s, p, n in acc[w]]
    return out, series


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--progress", required=True)
    ap.add_argument("--status", required=True)
    ap.add_argument("--marks", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    marks = load_marks(a.marks)
    lines = []
    say = lines.append

    updates = []
    if os.path.exists(a.progress):
        for line in open(a.progress):
            try:
                updates.append(json.loads(line))
            except ValueError:
                pass
    say("demo summary (%s)" % ("interrupted" if "interrupted" in marks else "complete"))
    say("  learner updates: %d" % len(updates))
    for leg in ("right", "left"):
        u = [x for x in updates if x.get("leg") == leg and x.get("mean_cost") is not None]
        if len(u) >= 2:
            c0, c1 = u[0]["mean_cost"], u[-1]["mean_cost"]
            say("  cost of the mean, %-5s leg: %.3f at its update %d -> %.3f at update %d (%+.1f %%)"
                % (leg, c0, u[0]["leg_update"], c1, u[-1]["leg_update"], 100 * (c1 - c0) / c0))

    forces, series = force_windows(a.truth, marks)
    if forces:
        for leg, name in enumerate(("right", "left")):
            b, f = forces["before"][leg], forces["after"][leg]
            if b[2] and f[2]:
                say("  interaction force, %-5s leg: RMS %.2f -> %.2f N (%+.1f %%), peak %.1f -> %.1f N"
                    % (name, b[0], f[0], 100 * (f[0] - b[0]) / b[0], b[1], f[1]))
        say("    (ground truth; before: the start policy, after: the learned mean, %.0f s each)"
            % ((marks.get("before_end", 0) - marks.get("before_start", 0)) / 1e9))
    else:
        say("  interaction force: no ground truth at %s" % a.truth)

    status = {}
    if os.path.exists(a.status):
        for line in open(a.status):
            try:
                s = json.loads(line)
            except ValueError:
                continue
            status.setdefault(s["service"], []).append(s)
    # The demo's own span: from the start of the "before" window to the end of "after".
    t_lo = marks.get("before_start", 0)
    t_hi = marks.get("after_end", marks.get("interrupted", 1 << 62))
    for svc in list(status):
        status[svc] = [s for s in status[svc] if t_lo <= s.get("stamp_ns", 0) <= t_hi]
    for svc in ("exo_can_io", "exo_gait_phase", "exo_trajectory", "exo_impedance"):
        h = status.get(svc, [])
        if len(h) < 2:
            say("  %-15s no ServiceStatus recorded" % svc)
            continue
        dt = (h[-1]["stamp_ns"] - h[0]["stamp_ns"]) / 1e9
        misses = h[-1]["deadline_misses"] - h[0]["deadline_misses"]
        gaps = h[-1]["seq_gaps"] - h[0]["seq_gaps"]
        say("  %-15s deadline misses %d in %.0f s (%.2f/s), seq gaps %d, state %s"
            % (svc, misses, dt, misses / dt if dt > 0 else 0, gaps, h[-1]["state"]))
    imp = status.get("exo_impedance", [])
    if imp:
        p50 = sorted(s["latency_p50_us"] for s in imp)
        p99 = sorted(s["latency_p99_us"] for s in imp)
        say("  end-to-end latency (SensorFrame stamp to JointCommand ready, exo_impedance, per 1 s "
            "report): p50 median %.0f us, p99 median %.0f us, p99 worst %.0f us, max %.0f us"
            % (p50[len(p50) // 2], p99[len(p99) // 2], p99[-1],
               max(s["latency_max_us"] for s in imp)))
    text = "\n".join(lines)
    print(text)
    os.makedirs(a.out, exist_ok=True)
    open(os.path.join(a.out, "summary.txt"), "w").write(text + "\n")

    if not shutil.which("gnuplot"):
        print("  (no plots: gnuplot is not installed)")
        return 0
    dat = os.path.join(a.out, "demo_cost.dat")
    with open(dat, "w") as f:
        for x in updates:
            if x.get("mean_cost") is not None:
                f.write("%d %s %g\n" % (x["update"], x["leg"], x["mean_cost"]))
    fdat = os.path.join(a.out, "demo_force.dat")
    t0 = series[0][0] if series else 0
    with open(fdat, "w") as f:
        for t, r, l in series:
            f.write("%.1f %.4f %.4f\n" % ((t - t0) / 1e9, r, l))
    rel = lambda k: (marks[k] - t0) / 1e9 if k in marks and series else None
    arrows = "".join("set arrow from %.1f, graph 0 to %.1f, graph 1 nohead dt 2 lc rgb 'gray'\n" % (x, x)
                     for x in (rel(k) for k in ("before_start", "learning_start", "learning_end", "after_start"))
                     if x is not None)
    gp = """set terminal png size 720,400 font ',10' noenhanced
set output '%s'
set title 'Learning online: cost of the mean rollout per update'
set xlabel 'update (both legs)'; set ylabel 'cost (Eq. 26-27) [1]'; set grid
plot '%s' using 1:(strcol(2) eq "right" ? $3 : 1/0) with linespoints title 'right leg', \
     '%s' using 1:(strcol(2) eq "left" ? $3 : 1/0) with linespoints title 'left leg'
set output '%s'
set title 'Interaction force (ground truth), RMS per second; dashed: before / learning / after'
set xlabel 'time [s]'; set ylabel 'RMS cuff force [N]'
%s
plot '%s' using 1:2 with lines title 'right leg', '%s' using 1:3 with lines title 'left leg'
""" % (os.path.join(a.out, "demo_cost.png"), dat, dat, os.path.join(a.out, "demo_force.png"),
       arrows, fdat, fdat)
    subprocess.run(["gnuplot"], input=gp.encode(), check=False)
    print("  plots: %s, %s" % (os.path.join(a.out, "demo_cost.png"), os.path.join(a.out, "demo_force.png")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
