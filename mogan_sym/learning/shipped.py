"""What ships in ``learned/``: each model's data (and the command that collects it), edges,
architecture options and training configuration -- one place for ``scripts/ship_models.py``,
the learning curve and docs/learning.md."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from mogan_sym.models.train import TrainConfig


@dataclass(frozen=True)
class Shipped:
    mode: str  # learned/<mode>/<model>/
    model: str
    data: str  # the training folder, or several separated by spaces (scripts/train.py --data A B)
    collect: str  # the command(s) that make ``data``
    edges: str
    options: dict = field(default_factory=dict)
    config: TrainConfig = TrainConfig()
    folder: str = ""  # under learned/<mode>/<model>/ (an ensemble member's ensemble/sSEED)

    @property
    def folders(self) -> list[str]:
        return self.data.split()

    @property
    def out(self) -> str:
        """The checkpoint's path under learned/."""
        return "/".join(p for p in (self.mode, self.model, self.folder, "model.pt") if p)

    def member(self, seed: int) -> Shipped:
        """The same training with initialisation seed ``seed`` (the episode split stays), as an ensemble member."""
        return replace(self, config=replace(self.config, seed=seed), folder=f"ensemble/s{seed}")

    def command(self) -> str:
        opts = " ".join(_flag(k, v) for k, v in self.options.items())
        c = self.config
        return (f"python scripts/train.py --model {self.model} --data {self.data} --edges {self.edges} {opts} "
                + (f"--batch-size {c.batch_size} " if c.batch_size != TrainConfig.batch_size else "")
                + f"--schedule {c.schedule} --max-epochs {c.max_epochs} --patience {c.patience} "
                f"--max-seconds {c.max_seconds:g} --lr {c.lr:g} "
                + (f"--curve-every {c.curve_every} " if c.curve_every else "")
                + (f"--seed {c.seed} " if c.seed != TrainConfig.seed else "") + f"--out learned/{self.out}"
                ).replace("  ", " ")


def _flag(key: str, value) -> str:
    key = key.replace("_", "-")
    if value is True:
        return f"--{key}"
    if value is False and key == "embed":
        return "--no-embed"
    return f"--{key} {value}"


LINEAR_DATA = "data/linear50k data/linear_steer20k"
LINEAR_COLLECT = ("python scripts/collect.py --points 50000 --seed 0 --out data/linear50k && python scripts/collect.py "
                  "--points 20000 --seed 1 --out data/linear_steer20k --policy steer --steer-model "
                  "learned/linear/steer/model.pt")
BRIDGE_DATA = "data/bridge_legs"
BRIDGE_COLLECT = "python scripts/collect.py --points 12000 --seed 0 --out data/bridge_legs --mode nonlinear --policy legs"

# every shipped model trains for at most 25 minutes on 2 cores. The linear models: the random 50,000 points and
# 20,000 steered ones, batches of 256 for 150 epochs (lr 8e-3; the same regime on the random points alone is not
# better: docs/learning.md, "Training", which gives each model's minutes)
LINEAR_CONFIG = TrainConfig(batch_size=256, lr=8e-3, schedule="cosine", max_epochs=150, patience=150,
                            max_seconds=1500.0, curve_every=5)
BRIDGE_CONFIG = TrainConfig(schedule="cosine", max_epochs=80, patience=80, max_seconds=1500.0, curve_every=5)
# MOGAAN: the regime grid on validation (docs/learning.md, "Training") chooses batches of 128
MOGAAN_CONFIG = replace(BRIDGE_CONFIG, batch_size=128, lr=6e-3, max_epochs=175, patience=175)
MOGAN_OPTIONS = {"e1": "rise"}
# the linear MOGAN: geo E1 (each network reads where every object sits below the compound's top; the E1 network
# predicts the new object's place), 70 epochs, the step budget at which it was compared with the other variants
# (docs/learning.md, "How E1 is predicted")
LINEAR_MOGAN_CONFIG = replace(LINEAR_CONFIG, max_epochs=70, patience=70)

SHIPPED_LINEAR_MOGAN = Shipped("linear", "mogan", LINEAR_DATA, LINEAR_COLLECT, "chain:prev", {"e1": "geo"},
                               LINEAR_MOGAN_CONFIG)
SHIPPED: tuple[Shipped, ...] = (
    SHIPPED_LINEAR_MOGAN,
    # MDS: three networks, one per effect, each early-stopped on its own, as MOGAN's are
    Shipped("linear", "mds", LINEAR_DATA, LINEAR_COLLECT, "chain:prev", {"split": True}, LINEAR_CONFIG),
    Shipped("nonlinear", "mogan", BRIDGE_DATA, BRIDGE_COLLECT, "alg1_all:prev", MOGAN_OPTIONS, BRIDGE_CONFIG),
    Shipped("nonlinear", "mogaan", BRIDGE_DATA, BRIDGE_COLLECT, "alg1_all:prev", MOGAN_OPTIONS, MOGAAN_CONFIG),
    Shipped("nonlinear", "moffan", BRIDGE_DATA, BRIDGE_COLLECT, "alg1_all:prev", {}, BRIDGE_CONFIG),
)


# Objects drawn from the inventory's families (docs/method.md, "Object families"), beside the inventory folders: what the models are
# retrained on for objects they never saw (``scripts/ship_models.py --families``). Each folder keeps a share of
# inventory objects per episode (FAMILY_SHARE: on validation, scripts/choose_share.py prefers it to the inventory
# alone at every family budget measured, docs/learning.md "Objects the models never saw"; no other share is
# collected yet).
FAMILY_SHARE = 0.5
FAMILY_DATA = {"linear": "data/linear_families50k", "nonlinear": "data/bridge_families12k"}
FAMILY_COLLECT = {
    "linear": f"python scripts/collect.py --points 50000 --seed 5 --out data/linear_families50k "
              f"--inventory-share {FAMILY_SHARE:g}",
    "nonlinear": f"python scripts/collect.py --points 12000 --seed 5 --out data/bridge_families12k --mode nonlinear "
                 f"--policy legs --inventory-share {FAMILY_SHARE:g}",
}


# the points of each folder above, for the step budget of a training on more folders
FOLDER_POINTS = {"data/linear50k": 50000, "data/linear_steer20k": 20000, "data/bridge_legs": 12000,
                 "data/linear_families50k": 50000, "data/bridge_families12k": 12000}


def with_families(s: Shipped) -> Shipped:
    """``s`` trained on its mode's family folder too: the same configuration at the same number of optimiser
    steps (epochs scaled down by the folders' points, rounded), so that the cosine schedule runs out within the
    time cap as it does on the inventory folders."""
    data = f"{s.data} {FAMILY_DATA[s.mode]}"
    scale = sum(FOLDER_POINTS[f] for f in s.folders) / sum(FOLDER_POINTS[f] for f in data.split())
    c = s.config
    config = replace(c, max_epochs=round(c.max_epochs * scale), patience=round(c.patience * scale))
    return replace(s, data=data, collect=f"{s.collect} && {FAMILY_COLLECT[s.mode]}", config=config)
