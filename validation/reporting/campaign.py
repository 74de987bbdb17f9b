"""The campaign's status table: every study under validation/ with an `args`
file, and whether its results are in."""

from __future__ import annotations

from .folders import folder, study


def block_campaign() -> str:
    rows = ["| study | what | status |", "|---|---|---|"]
    for args in sorted(folder().glob("*/args")):
        name = args.parent.name
        what = next((l[1:].strip() for l in args.read_text().splitlines() if l.startswith("#")), "")
        s = study(name)
        if s is not None:
            status = f"done {s.date} at {s.commit}"
        else:
            kept = len(list((args.parent / "partial" / "replicas").glob("*.json")))
            status = f"pending ({kept} replicas kept in `partial/`)" if kept else "pending"
        what = what.replace("|", "\\|")
        rows.append(f"| `{name}/` | {what} | {status} |")
    return "\n".join(rows)


def claims() -> list[str]:
    return []


BLOCKS = {"campaign": block_campaign}
