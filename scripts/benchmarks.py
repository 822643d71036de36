"""Run the benchmarks and write docs/benchmarks.md from what they measured.

    python scripts/benchmarks.py              # cargo bench, the Python benches, the page
    python scripts/benchmarks.py --skip-run   # the page from the last run's results
    python scripts/benchmarks.py --skip-ppo   # all but the PPO training (about 20 minutes)
    python scripts/benchmarks.py --only-ppo   # the PPO training alone, into the last run's page

Every number of the page comes from the last run (its PPO section, after
``--only-ppo``, from the PPO run that replaced it): criterion's estimates
(``target/criterion/**/new/estimates.json``), the lines the benches print
(single-step medians and p99, simulated against wall time) and the Python
benches' output. The Python benches run when ``limb_mpc`` is importable by
the interpreter running this script (``benches/python_step.py``) and when
the peers' solvers are too (``benches/peers/compare.py``; its
requirements.txt); otherwise the page says so. Run it on an otherwise idle
machine: the page states the machine and that the times are of one run.
"""

import argparse
import datetime
import json
import os
import pathlib
import platform
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
CRITERION = ROOT / "target" / "criterion"
LOG = ROOT / "target" / "benchmarks-output.txt"
BENCHES = ["controller_step", "sim", "supervisor", "spatial_step"]

#: The targets the project holds its speed to: (what, how the page reads
#: it, the bound, "max" or "min").
TARGETS = {
    "step": ("controller step, Goal-1 lift in order, default method (median of single steps)", "us", 40.0, "max"),
    "real_time": ("a whole nominal Goal-1 trial, simulated / wall time", "x real time", 100.0, "min"),
    "supervision": ("supervision per tick (supervised less bare, paired, per tick)", "us", 3.0, "max"),
    "reachability": ("reachability check of one pose, Goal 1, K = 1000 N/m", "us", 5.0, "max"),
    "estimator": ("gravity estimator, per tick", "us", 1.0, "max"),
    "py_overhead": ("Python overhead of Controller.step", "us", 10.0, "max"),
    "vec_speedup": ("native vector env with 2 sub-envs, env steps/s against one env", "x", 1.8, "min"),
    "vec_overhead": ("native vector env's overhead per step over its physics", "%", 5.0, "max"),
    "ppo": ("PPO's evaluation episodes that reach Goal 1 within the training budget", "episodes", 1.0, "min"),
    "step3d_exact": ("3D controller step with exact cones (active set, sequential QPs)", "us", 50.0, "max"),
    "step3d_pyramid": ("3D controller step with the sampled pyramid and step directions (active set)", "us", 20.0, "max"),
    "real_time_3d": ("a whole default 3D trial, simulated / wall time", "x real time", 20.0, "min"),
}


def run(cmd, **kw):
    print("$", " ".join(cmd), flush=True)
    return subprocess.run(cmd, cwd=ROOT, text=True, capture_output=True, **kw)


def criterion_estimates():
    """{full id: (mean ns, lower ns, upper ns)} of the last run."""
    out = {}
    for bench in CRITERION.glob("**/new/benchmark.json"):
        meta = json.loads(bench.read_text())
        est = json.loads((bench.parent / "estimates.json").read_text())["mean"]
        ci = est["confidence_interval"]
        out[meta["full_id"]] = (est["point_estimate"], ci["lower_bound"], ci["upper_bound"])
    return out


def us(ns):
    return ns / 1e3


def fmt_time(ns):
    if ns >= 1e8:
        return f"{ns / 1e9:.3f} s"
    if ns >= 1e5:
        return f"{ns / 1e3:.1f} us" if ns < 1e6 else f"{ns / 1e6:.2f} ms"
    return f"{ns / 1e3:.2f} us"


def estimate_rows(est, prefixes):
    """The page's rows of the criterion estimates whose names start with one of `prefixes`, in name order."""
    return [
        f"| {k} | {fmt_time(m)} | {fmt_time(lo)} - {fmt_time(hi)} |"
        for k, (m, lo, hi) in sorted(est.items())
        if k.startswith(prefixes)
    ]


def find(est, prefix):
    for k, v in est.items():
        if k.startswith(prefix):
            return k, v
    return None, None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skip-run", action="store_true", help="write the page from the last run")
    ap.add_argument(
        "--skip-ppo",
        action="store_true",
        help="leave out the PPO training (about 20 minutes); the page says it was not run",
    )
    ap.add_argument(
        "--only-ppo",
        action="store_true",
        help="run the PPO training alone and put it in the last run's output in place of that run's PPO section",
    )
    args = ap.parse_args()
    if args.only_ppo:
        if not LOG.exists():
            sys.exit(f"no earlier run's output at {LOG}: run the script without --only-ppo first")
        ppo = run([sys.executable, "benches/python_ppo.py"])
        alone = "run on its own after the rest (`scripts/benchmarks.py --only-ppo`): "
        section = "PPO_RUN\n" + alone + (ppo.stdout if ppo.returncode == 0 else f"not run: {ppo.stderr[-300:]}")
        text, n = re.subn(r"PPO_RUN\n.*?(?=\nPEERS\n)", lambda _: section.rstrip("\n"), LOG.read_text(), flags=re.S)
        if n != 1:
            sys.exit(f"{LOG} has no PPO section to replace")
        LOG.write_text(text)
    elif not args.skip_run:
        log = []
        for b in BENCHES:
            r = run(["cargo", "bench", "--locked", "--bench", b])
            log.append(r.stderr + r.stdout)
            if r.returncode != 0:
                sys.exit(f"cargo bench --bench {b} failed:\n{r.stderr[-2000:]}")
        py = run([sys.executable, "benches/python_step.py"])
        log.append("PYTHON_STEP\n" + (py.stdout if py.returncode == 0 else f"not run: {py.stderr[-300:]}"))
        vec = run([sys.executable, "benches/python_vec_env.py"])
        log.append("VEC_ENV\n" + (vec.stdout if vec.returncode == 0 else f"not run: {vec.stderr[-300:]}"))
        if args.skip_ppo:
            log.append("PPO_RUN\nnot run in this run (`scripts/benchmarks.py --skip-ppo`).")
        else:
            ppo = run([sys.executable, "benches/python_ppo.py"])
            log.append("PPO_RUN\n" + (ppo.stdout if ppo.returncode == 0 else f"not run: {ppo.stderr[-300:]}"))
        peers = run([sys.executable, "benches/peers/compare.py"])
        log.append("PEERS\n" + (peers.stdout if peers.returncode == 0 else f"not run: {peers.stderr[-300:]}"))
        LOG.write_text("\n".join(log))
    text = LOG.read_text() if LOG.exists() else ""
    est = criterion_estimates()
    write(est, text)


def write(est, text):
    cpu = "unknown"
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    rustc = subprocess.run(["rustc", "--version"], text=True, capture_output=True).stdout.strip()
    mtimes = [p.stat().st_mtime for p in CRITERION.glob("**/new/estimates.json")]
    when = datetime.datetime.fromtimestamp(max(mtimes), datetime.timezone.utc).date() if mtimes else "never"
    md = ["# Benchmarks", ""]
    md.append(
        "Generated by `python scripts/benchmarks.py` from one run of `cargo bench --bench controller_step "
        "--bench sim --bench supervisor --bench spatial_step` and the Python benches; nothing on this page is typed in. "
        f"Machine: {os.cpu_count()} cores, `{cpu}`, {platform.python_implementation()} "
        f"{platform.python_version()}, `{rustc}`, release profile; run on {when}. Times on a shared VM vary "
        "from run to run by tens of percent: compare rows of one run, and rerun the script before comparing runs."
    )
    md.append("")
    measured = {}

    # Controller step.
    md += ["## Controller step (`cargo bench --bench controller_step`)", ""]
    md.append(
        "Criterion's mean estimates (95% interval), and for the steps the medians and p99 of single timed steps "
        "the bench prints (20 000 at the start state; 20 passes over the Goal-1 lift and return on the "
        "quasistatic plant, in order, so that each step warm-starts from the one before, as in a trial). The "
        "steps use `MpcParams::recommended()`; the default method is `QpMethod::WarmActiveSet` (the previous "
        "step's active set checked against the KKT conditions, a few primal active-set iterations when it is "
        "wrong, Clarabel when no certified answer is found; docs/controller.md, \"Solving the QP\")."
    )
    md += ["", "| what | mean | 95% interval |", "| --- | --- | --- |"]
    md += estimate_rows(est, ("linearize", "build QP", "controller step", "QP:"))
    lines = [l for l in text.splitlines() if re.match(r"^\w+: .*median [\d.]+ us, p99 [\d.]+ us", l)]
    if lines:
        md += ["", "Single steps, as printed:", ""]
        md += [f"- `{l.strip()}`" for l in lines]
    for l in lines:
        if l.startswith("WarmActiveSet: Goal-1 lift"):
            measured["step"] = float(re.search(r"median ([\d.]+) us", l).group(1))

    # Simulator.
    md += ["", "## Simulator (`cargo bench --bench sim`)", ""]
    md.append("One physics step is the impedance law, Rapier and the contact reading at 1 kHz; a trial runs on one core.")
    md += ["", "| what | mean | 95% interval | simulated / wall |", "| --- | --- | --- | --- |"]
    for k, (m, lo, hi) in sorted(est.items()):
        if k.startswith(("physics step", "trial/")):
            ratio = f"{1e-3 / (m / 1e9):.0f}x real time" if k.startswith("physics step") else ""
            md.append(f"| {k} | {fmt_time(m)} | {fmt_time(lo)} - {fmt_time(hi)} | {ratio} |")
    ratios = re.findall(r"^(.+?): ([\d.]+) s simulated in ([\d.]+) s wall = (\d+)x real time", text, re.M)
    if ratios:
        md += ["", "Whole trials, as printed (one run each):", ""]
        md += [f"- {name}: {sim} s simulated in {wall} s wall, {x}x real time" for name, sim, wall, x in ratios]
    _, trial = find(est, "trial/whole Goal-1 trial")
    goal1 = [r for r in ratios if r[0].startswith("Goal-1 trial")]
    if trial and goal1:
        measured["real_time"] = float(goal1[0][1]) / (trial[0] / 1e9)

    # Supervisor.
    md += ["", "## Safety supervision (`cargo bench --bench supervisor`)", ""]
    md.append(
        "The same measurements of a supervised Goal-1 lift and return run through the task and the controller "
        "alone (bare), through the supervisor, and through the monitor's checks alone. The supervision per tick "
        "is the paired row over the ticks: each of its iterations runs the bare and the supervised lift back to "
        "back (which goes first alternating) and counts the supervised less the bare time, so that both read "
        "the same moment of the machine; the difference of the first two rows' means is given beside it."
    )
    md += ["", "| what | mean | 95% interval |", "| --- | --- | --- |"]
    md += estimate_rows(est, ("bare task", "supervised ticks", "supervised less bare", "monitor checks", "supervisor setup", "gravity estimator", "reachability check"))
    kb, bare = find(est, "bare task + controller, ")
    _, sup = find(est, "supervised ticks, ")
    _, mon = find(est, "monitor checks alone, ")
    _, paired = find(est, "supervised less bare, paired, ")
    _, gest = find(est, "gravity estimator, ")
    _, reach = find(est, "reachability check, Goal 1, K = 1000")
    n = int(re.search(r"(\d+) ticks", kb).group(1)) if kb else 0
    if paired and n:
        per = us(paired[0]) / n
        measured["supervision"] = per
        line = f"Supervision per tick: {fmt_time(paired[0])} / {n} = {per:.2f} us paired"
        if bare and sup:
            line += f"; ({fmt_time(sup[0])} - {fmt_time(bare[0])}) / {n} = {us(sup[0] - bare[0]) / n:.2f} us from the separate means"
        md += ["", line + (f"; the monitor's checks alone: {us(mon[0]) / n:.2f} us per tick." if mon else ".")]
    if gest and n:
        measured["estimator"] = us(gest[0]) / n
    if reach:
        measured["reachability"] = us(reach[0])

    # The 3D step.
    md += ["", "## The 3D controller step (`cargo bench --bench spatial_step`)", ""]
    md.append(
        "The spatial leg (`SpatialModel::leg()`: 3-DOF hip, knee) held by normal forces, stepping towards a lift "
        "with abduction. `SpatialController` (the warm-started active set: sequential QPs for the exact cones, the "
        "sampled forms' rows posed as they bind; Clarabel when it certifies nothing) over the 12 states of a closed "
        "loop on the leg's equilibrium, in order, each step warm-started from the one before as in a trial: with "
        "Eq. 11 and 12 as exact second-order cones, in the paper's sampled forms (8-facet friction pyramid, 26 step "
        "directions), and with each pad a patch of two points. The same step from Clarabel set up from scratch "
        "(`solve_spatial_step`), and the 3D linear model alone."
    )
    md += ["", "| what | mean | 95% interval |", "| --- | --- | --- |"]
    md += estimate_rows(est, "3D ")
    _, exact3 = find(est, "3D controller step, closed loop in order (active set): exact cones")
    _, pyr3 = find(est, "3D controller step, closed loop in order (active set): 8-facet pyramid")
    if exact3:
        measured["step3d_exact"] = us(exact3[0])
    if pyr3:
        measured["step3d_pyramid"] = us(pyr3[0])
    _, trial3 = find(est, "3D trial/the default lift")
    sim3 = re.search(r"^3D trial \(default lift\): ([\d.]+) s simulated", text, re.M)
    if trial3 and sim3:
        measured["real_time_3d"] = float(sim3.group(1)) / (trial3[0] / 1e9)
        md += ["", f"The whole default 3D trial: {sim3.group(1)} s simulated (settling included) in {fmt_time(trial3[0])}, "
               f"{measured['real_time_3d']:.0f}x real time."]

    # Python.
    md += ["", "## Python overhead of `Controller.step` (`python benches/python_step.py`)", ""]
    py = re.search(r"PYTHON_STEP\n(.*)", text)
    line = py.group(1).strip() if py else "not run"
    md.append(
        "`Controller.step` called from Python against the same step inside Rust (`Controller.time_rust_steps`), "
        f"interleaved: {line}"
    )
    over = re.search(r"Python overhead: median ([\d.]+) us", line)
    if over:
        measured["py_overhead"] = float(over.group(1))

    # Vector env.
    md += ["", "## The Gymnasium env, one and vectorised (`python benches/python_vec_env.py`)", ""]
    md.append(
        "Env steps per second with zero actions (episodes to their time-out, then reset): one `LegLiftEnv`, the "
        "native `LegLiftVectorEnv` (the worlds stepped in parallel in Rust), the bare `VecLiftEnv.step` under it, "
        "and Gymnasium's `SyncVectorEnv` and `AsyncVectorEnv` of the same env."
    )
    vec = [l[4:] for l in text.splitlines() if l.startswith("VEC ")]
    md += [""] + ([f"- {l}" for l in vec] if vec else ["not run"])
    native = re.search(r"LegLiftVectorEnv\((\d+)\): \d+ env steps/s, ([\d.]+)x one env", text)
    over = re.search(r"overhead of the wrapper per env step: .* \(([-\d.]+)%[;)]", text)
    if native:
        measured["vec_speedup"] = float(native.group(2))
    if over:
        measured["vec_overhead"] = float(over.group(1))

    # Training.
    md += ["", "## Training PPO on the fixed-goal leg (`python benches/python_ppo.py`)", ""]
    ppo = re.search(r"PPO_RUN\n(.*)", text)
    md.append(
        "Stable-Baselines3's PPO with the setup the env's docs recommend (the registered env: normalised actions "
        "and observations, its time limit; the reward normalised by `VecNormalize`), Goal 1 of the paper, then "
        "evaluation episodes against `MpcPolicy` (extra `limb_mpc[rl]`): "
        + (ppo.group(1).strip() if ppo else "not run")
    )
    reached = re.search(r"reached Goal 1 in (\d+) of (\d+) evaluation episodes", ppo.group(1)) if ppo else None
    if reached:
        measured["ppo"] = float(reached.group(1))

    # Peers.
    md += ["", "## Peers: the controller's QP (`python benches/peers/compare.py`)", ""]
    md.append(
        "Every QP of the nominal Goal-1 and Goal-2 trials (`benches/fixtures/qp_trials.json`, written by "
        "`cargo run --release --example record_qps`) solved in one process by our binding and by peers; the "
        "script fails when a solution differs from the controller's by more than 1e-5 m."
    )
    peers = text.split("PEERS\n", 1)[1] if "PEERS\n" in text else "not run"
    table = [l for l in peers.splitlines() if l.startswith("|")]
    md += [""] + (table if table else [peers.strip().splitlines()[0] if peers.strip() else "not run"])

    # Targets.
    md += ["", "## Targets", "", "| target | bound | this run | held |", "| --- | --- | --- | --- |"]
    for key, (what, unit, bound, kind) in TARGETS.items():
        v = measured.get(key)
        cell = "not measured" if v is None else f"{v:.0f}{unit}" if unit == "x real time" else f"{v:.2f} {unit}"
        held = "-" if v is None else ("yes" if (v <= bound if kind == "max" else v >= bound) else "**no**")
        sign = "at most" if kind == "max" else "at least"
        md.append(f"| {what} | {sign} {bound:g} {unit} | {cell} | {held} |")
    (ROOT / "docs" / "benchmarks.md").write_text("\n".join(md) + "\n")
    print("wrote docs/benchmarks.md")


if __name__ == "__main__":
    main()
