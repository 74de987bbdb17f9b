"""Trial moves per second of the paper hopper (2048 discs) from Python:
the built-in GaussianTetris and the same rule written in Python, stepped
by a Simulation and run by Scenario.run on 1 and 2 threads (the figures
of the README's "From Python" section).

    python python/bench/move_rule_speed.py
"""

import tempfile
import time

import discflow

BUILTIN = 'proposal = { type = "GaussianTetris", sigma = 0.05, alpha = 0.333 }'
TEXT = discflow.example_text("quickstart")


class DrivenGauss:
    def propose(self, i, state, rng):
        return 0.05 * rng.normal(), 0.05 * rng.normal() - 0.333 * 0.05


def rate(moves, seconds):
    return f"{moves / seconds:.2e} trial moves/s"


def main():
    discflow.register_proposal("bench-gauss", DrivenGauss())
    python_rule = TEXT.replace(BUILTIN, 'proposal = { type = "Python", rule = "bench-gauss" }')
    for label, text, cycles in [("built-in", TEXT, 2000), ("Python rule", python_rule, 40)]:
        sim = discflow.Simulation(discflow.Scenario.from_toml(text))
        t = time.perf_counter()
        sim.advance(cycles)
        print(f"Simulation, {label}: {rate(cycles * 2048, time.perf_counter() - t)}")
    short = {"run.warmup": 10, "run.measure": 50, "run.replicas": 2}
    scenario = discflow.Scenario.from_toml(python_rule, set=short)
    for threads in (1, 2):
        with tempfile.TemporaryDirectory() as out:
            t = time.perf_counter()
            scenario.run(out=out, threads=threads, progress=False)
            seconds = time.perf_counter() - t
        print(f"run, Python rule, {threads} thread(s): {rate(2 * 60 * 2048, seconds)}")


if __name__ == "__main__":
    main()
