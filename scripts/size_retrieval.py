#!/usr/bin/env python
"""Do object features carry size? python scripts/size_retrieval.py --reference R.npz --query Q.npz [--ae A] [--json]

For every upright crop of the query file (unseen objects: python scripts/collect_crops.py --out Q.npz --seed 1
--inventory-share 0 --novel), its nearest neighbour among the reference crops' features (autoencoder latent +
depth min/max, each standardised), and how far the neighbour's height, width, depth, hole and rod are from the
object's own, in mm (median, 90th percentile; target: median size error <= 3 mm).
"""

from __future__ import annotations

import argparse
import json

from mogan_sym.cli import EXIT_CODES, run_main
from mogan_sym.models.paths import AE_PATH


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reference", required=True, help="crops whose objects are known (scripts/collect_crops.py)")
    ap.add_argument("--query", required=True, help="crops of unseen objects")
    ap.add_argument("--ae", default=str(AE_PATH), help="the autoencoder whose latent the features hold")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory
    from mogan_sym.learning.descriptors import load_crops, size_retrieval
    from mogan_sym.models.checkpoint import load_autoencoder

    r = size_retrieval(load_autoencoder(a.ae), load_crops(a.reference), load_crops(a.query),
                       load_inventory(DEFAULT_INVENTORY).camera.height)
    r["ae"] = a.ae
    if a.json:
        print(json.dumps(r))
        return 0
    print(f"nearest-neighbour size retrieval: {r['query_crops']} upright query crops against {r['reference_crops']} "
          f"reference crops, features of {a.ae}; neighbour of the same kind {r['kind_match']:.3f}")
    print("error in mm, median / p90 (n):")
    rows = [("all", r["all"], r["kind_match"])] + [(k, v, v["kind_match"]) for k, v in r["by_kind"].items()]
    for label, v, _ in rows:
        cells = [f"{k} {v[k]['median_mm']:.1f} / {v[k]['p90_mm']:.1f} ({v[k]['n']})" for k in
                 ("size", "height", "width", "depth", "hole_diameter", "rod_diameter", "height_from_depth") if v.get(k)]
        print(f"  {label:<5} " + ", ".join(cells))
    verdict = "met" if r["all"]["size"]["median_mm"] <= r["target_median_mm"] else "MISSED"
    print(f"median size error {r['all']['size']['median_mm']:.2f} mm (target <= {r['target_median_mm']:g} mm): {verdict}")
    return 0


if __name__ == "__main__":
    run_main(main)
