"""``make smoke``: every experiment in conf/experiment/ on the tiny world with tiny counts, each in its own
process, against a throw-away store (outputs/smoke/) -- so a change that breaks any experiment fails in
minutes. An experiment without an entry below still runs, with just the tiny world."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TINY = ["world=synthetic_tiny"]
MC = ["task.n_trials=2", "task.frames=30", "task.publish_dir=null", "task.progress=false"]
OVERRIDES = {
    "characterize_6500": ["data.datasets.characterization.n=16", "characterize.chunk_size=8",
                          "characterize.publish_dir=null"],
    "eval_detector": ["data.datasets.test.n=8", "task.publish_dir=null"],
    "fault_matrix": MC,
    "make_datasets": ["data.datasets.train.n=8", "data.datasets.test.n=4", "data.datasets.trajectory.n=8",
                      "data.datasets.characterization.n=8"],
    "mc_1km_500": MC,
    "mc_1km_500_guarded": [*MC, "task.realizations=2"],  # its 50 truths' frames otherwise: minutes on the tiny world
    "mc_5km": MC,
    "mc_ortho_no_altimeter": MC,
    "train_challenge": ["data.datasets.train.n=6", "trainer.max_epochs=1", "+trainer.limit_train_batches=1",
                        "+trainer.limit_val_batches=1", "task.batch_size=2", "model.encoder=tu-mobilenetv3_small_100",
                        "model.decoder_channels=[64,32,16,8,8]"],
    "train_detector": ["data.datasets.train.n=12", "trainer.max_epochs=1", "+trainer.limit_train_batches=2",
                       "+trainer.limit_val_batches=1", "task.batch_size=4"],
    "tune_extraction": ["data.datasets.train.n=20"],
}  # fmt: skip
# the faint-crater fine-tunes and their control: a few scenes and patches, two steps
FINE_TUNE = ["data.datasets.train.n=12", "task.scene_bank.n=6", "task.dataset_patches=4", "trainer.max_epochs=1",
             "+trainer.limit_train_batches=2", "+trainer.limit_val_batches=1", "task.batch_size=4"]  # fmt: skip
OVERRIDES.update(
    {name: FINE_TUNE for name in ("train_detector_faint", "train_detector_faint_control", "train_detector_faint_long")}
)


def experiments() -> list[str]:
    return sorted(p.stem for p in (REPO / "conf" / "experiment").glob("*.yaml"))


def command(name: str) -> list[str]:
    extra = OVERRIDES.get(name, [])
    if name == "build_world":  # never overwrite the committed figure of the default world
        extra = ["task.tiles=none", f"task.figure={tempfile.gettempdir()}/trn-smoke-world.png"]
    if name == "fit_lean":  # a map with a sun to turn; never overwrite the shipped calibration
        extra = ["map=world_sensed", "data.datasets.train.n=3", "task.sun_azimuths_deg=[30,150,270]",
                 f"task.output={tempfile.gettempdir()}/trn-smoke-lean.json", "task.publish_dir=null"]  # fmt: skip
    return [sys.executable, "-m", "trn.run", f"+experiment={name}", *TINY, *extra]


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m trn.workflow.smoke", description=__doc__)
    parser.add_argument("names", nargs="*", help="experiments (default: all)")
    parser.add_argument("--output-dir", default=str(REPO / "outputs" / "smoke"))
    args = parser.parse_args()
    names = args.names or experiments()
    env = {**os.environ, "TRN_OUTPUT_DIR": args.output_dir}
    failed = []
    for name in names:
        start = time.perf_counter()
        p = subprocess.run(command(name), cwd=REPO, env=env, capture_output=True, text=True)
        ok = p.returncode == 0
        print(f"{'ok  ' if ok else 'FAIL'} {name:<24} {time.perf_counter() - start:6.1f} s", flush=True)
        if not ok:
            failed.append(name)
            print("\n".join("    " + line for line in p.stderr.strip().splitlines()[-15:]))
    print(
        f"\nsmoke: {len(names) - len(failed)}/{len(names)} experiments ran" + (f"; failed: {failed}" if failed else "")
    )
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
