"""Held out: each of the two changes of the grown search's best reading alone.

The best reading of the search over the grown space differs from today's defaults in
A's request lifetime (5 steps) and the speaker's body (its last move again). This runs
each change alone, both together and the defaults on the shipped search file's held-out
seed sets (full paper sweeps), into the given results database (the search's, whose
stored runs are reused), and prints and writes their replication probabilities::

    python docs/search/grown/single_changes.py search.db single-changes.json
"""

import json
import sys

from bodyexp.experiments import search as sr
from bodyexp.experiments.storage.store import Store
from bodyexp.experiments.spec import config_path
from bodyexp.experiments.sweeps.sweep import run_sweep
from bodyexp.model.config import read_toml


def main(db: str, out: str) -> None:
    data = read_toml(config_path("search"))
    data.pop("quick", None)
    study = sr.parse_search(data)
    d = study.default
    readings = {
        "lifetime_a=5": {**d, "lifetime_a": 5},
        "speaker_body=last-move": {**d, "speaker_body": "last-move"},
        "lifetime_a=5, speaker_body=last-move": {**d, "lifetime_a": 5, "speaker_body": "last-move"},
        "lifetime_a=5, speaker_body=last-move, fig8_steps=first-goal": {
            **d,
            "lifetime_a": 5,
            "speaker_body": "last-move",
            "fig8_steps": "first-goal",
        },
        "defaults": d,
    }
    with Store(db) as st:
        rep = run_sweep(sr.heldout_specs(study, list(readings.values())), st, progress=True)
    print(f"ran {rep.ran}, already stored {rep.already}, {rep.seconds:.0f} s", file=sys.stderr)
    with Store(db, readonly=True) as st:
        rows = sr.heldout_rows(st, study, list(readings.values()))
    names = {json.dumps(v, sort_keys=True): k for k, v in readings.items()}
    result = []
    for r in rows:
        result.append(
            {
                "reading": names[json.dumps(r["reading"], sort_keys=True)],
                "agreed": r["agreed"],
                "score": r["score"],
                "sets": {str(s): p for s, p in r["sets"].items()},
            }
        )
        print(json.dumps(result[-1]))
    with open(out, "w") as f:
        json.dump(result, f, indent=1)


if __name__ == "__main__":
    main(*sys.argv[1:3])
