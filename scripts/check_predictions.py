"""Whether the shipped models still predict bit for bit what they did: write their predictions on
fixed queries, or compare them with a file written before a change.

    python scripts/check_predictions.py --write BEFORE.pt      # before the change
    python scripts/check_predictions.py --against BEFORE.pt    # after it: exit 1 on any difference

The queries: every card's model under learned/ alone and as its ensemble, on the first 300 points
of the fixture shard of its mode (tests/fixtures/), and the learned oracle (the fused ensemble)
on every first placement of domains/bridge.yaml and domains/tallest.yaml and on every second one
after the first. Equal means ``torch.equal`` on every tensor (same machine and library versions).
"""

from __future__ import annotations

import argparse

from mogan_sym.cli import EXIT_CODES, run_main

FIXTURES = {"linear": "tests/fixtures/linear_shard", "nonlinear": "tests/fixtures/bridge_shard"}


def predictions() -> dict:
    """Every prediction tensor, by (model folder relative to learned/, ensemble, batch, field)."""
    import torch
    from torch_geometric.loader import DataLoader

    from mogan_sym.data import load_dataset
    from mogan_sym.data.format import dataset_inventory
    from mogan_sym.models.autoencoder import state_sha256
    from mogan_sym.models.checkpoint import load_autoencoder
    from mogan_sym.models.ensemble import load_effect_model
    from mogan_sym.models.features import dataset_graphs
    from mogan_sym.models.paths import AE_PATH, LEARNED
    from mogan_sym.oracles.registry import make_oracle
    from mogan_sym.planning.oracle import Query
    from mogan_sym.planning.spec import load_spec

    ae = load_autoencoder(AE_PATH)
    sha = state_sha256(ae)
    out = {}
    for card in sorted(LEARNED.glob("*/*/card.json")):
        mode, where = card.parts[-3], str(card.parent.relative_to(LEARNED))
        ds = load_dataset(FIXTURES[mode])
        for ensemble in (False, True):
            model, meta = load_effect_model(card.parent / "model.pt", sha, ensemble)
            graphs = dataset_graphs(ds, ae, dataset_inventory(ds).actions(ds.mode), meta["edges"])[:300]
            model.eval()
            with torch.no_grad():
                for i, batch in enumerate(DataLoader(graphs, batch_size=64)):
                    p = model(batch)
                    for f in ("e1", "e2", "hit", "e3", "e1_std"):
                        if getattr(p, f, None) is not None:
                            out[f"{where}:{ensemble}:{i}:{f}"] = getattr(p, f).clone()
    for name in ("bridge", "tallest"):
        task = load_spec(f"domains/{name}.yaml")
        oracle, root = make_oracle(task), task.root()
        first = [Query(root, n, a) for n in task.objects for a in task.actions]
        res = oracle.predict(first)
        s = root.then(first[0].name, first[0].action, res[0], task.info.identity)
        res += oracle.predict([Query(s, n, a) for n in task.objects if n != first[0].name for a in task.actions])
        for i, r in enumerate(res):
            out[f"oracle:{name}:{i}"] = torch.tensor([*r.e1.ravel(), *r.e2.ravel(), *r.hit.ravel(), r.p_collapse,
                                                      *r.box, r.spread], dtype=torch.float64)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=EXIT_CODES + "; 1 a prediction differs")
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", metavar="FILE", help="write the predictions to FILE")
    group.add_argument("--against", metavar="FILE", help="compare the predictions with FILE")
    a = ap.parse_args()
    import torch

    now = predictions()
    if a.write:
        torch.save(now, a.write)
        print(f"wrote {len(now)} prediction tensors to {a.write}")
        return 0
    before = torch.load(a.against, weights_only=True)
    differ = sorted(k for k in before.keys() | now.keys()
                    if k not in before or k not in now or not torch.equal(before[k], now[k]))
    print(f"{len(now)} prediction tensors; {len(differ)} differ from {a.against}" +
          "".join(f"\n  {k}" for k in differ[:20]))
    return 1 if differ else 0


if __name__ == "__main__":
    run_main(main)
