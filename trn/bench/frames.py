"""The Monte Carlo's render + detect path (`measurement=cnn`: every truth's frames rendered in memory and
detected in batches, trn.sim.setup.render_and_detect), frames/s side by side in one run: each stage alone
on one core (rendering, the network as it runs there -- int8 where the experiment sets detector.precision=int8,
beside its float network --, the ellipse extraction), the network before this path's optimisations (eager,
contiguous memory, two threads), and the whole path as the Monte Carlo runs
it -- truths shared among one process per core -- against the ~30 frames/s that `make mc`'s 25,000 frames
in 15 minutes need."""

from __future__ import annotations

import time
import uuid

import numpy as np
import torch

from trn.bench.navigation import _compose

TARGET_FRAMES_S = 30.0


def run(n_frames: int = 64, path_frames: int = 1500, short_frames: int = 300) -> dict[str, float]:
    from hydra.utils import instantiate

    from trn.data.maps import normalize_percentile
    from trn.detect.extract import extract_craters
    from trn.geo.cameras import nadir_pose
    from trn.sim.setup import detections_path, for_many_frames, render_and_detect

    cfg = _compose(["+experiment=mc_5km", "logger=none"])
    world_map, camera, detector = instantiate(cfg.map), instantiate(cfg.camera), instantiate(cfg.detector)
    traj = instantiate(cfg.data.datasets.trajectory)
    poses = [nadir_pose(np.array([r.x, r.y, r.z])) for r in traj.itertuples(index=False)]
    if hasattr(world_map, "prefetch"):
        world_map.prefetch(camera, poses)  # tiles built once, outside the timing
    normalize = dict(cfg.data.normalize)
    model, threads = detector.model, torch.get_num_threads()
    rates = {}

    def timed(name, fn, n):
        start = time.perf_counter()
        out = fn()
        rates[name] = n / (time.perf_counter() - start)
        return out

    torch.set_num_threads(1)
    images = timed("render", lambda: [normalize_percentile(world_map.render(camera, p), **normalize)
                                      for p in poses[:n_frames]], n_frames)  # fmt: skip
    model.frozen_inference = False  # before: eager, contiguous memory, all threads
    torch.set_num_threads(threads)
    net = model.net.to(memory_format=torch.contiguous_format)
    batches = [torch.stack([_tensor(im) for im in images[i : i + detector.batch_size]])
               for i in range(0, n_frames, detector.batch_size)]  # fmt: skip
    with torch.inference_mode():
        net(batches[0])
        timed("network_before", lambda: [net(b) for b in batches], n_frames)
    torch.set_num_threads(1)
    for_many_frames(detector)
    precision = getattr(detector, "precision", "fp32")
    int8 = model.__dict__.get("_int8")
    if int8 is not None:  # the float network as the path ran it before int8 (channels-last, frozen trace)
        model.use_int8(None)
        list(model.probabilities(images[: detector.batch_size], detector.batch_size))
        timed("network_fp32", lambda: list(model.probabilities(images, detector.batch_size)), n_frames)
        model.use_int8(int8)
    list(model.probabilities(images[: detector.batch_size], detector.batch_size))  # trace + warm-up
    probs = timed("network", lambda: list(model.probabilities(images, detector.batch_size)), n_frames)
    # the detector's own extractor for its head (the centernet default's peaks, or the masks head's ellipses)
    timed("extract", lambda: [model.extract(p, **detector.thresholds) for p in probs], n_frames)
    if model.head == "masks":  # beside it, the rim-only circle search that such a detector leaves out: detector=cnn's
        full = _compose(["+experiment=mc_5km", "detector=cnn", "logger=none"]).detector.extraction
        other = {**detector.thresholds, "rim_only_min_px": full.rim_only_min_px,
                 "rim_only_max_px": full.rim_only_max_px}  # fmt: skip
        other_name, other_label = "extract_rim_only", "the same with the rim-only search, detector=cnn's"
        timed(other_name, lambda: [extract_craters(p[0], p[1], **other) for p in probs], n_frames)
    else:  # beside it, the same peaks without the rim-circle refinement of the large ones
        other = {k: v for k, v in detector.thresholds.items() if not k.startswith("rim_")}
        other_name, other_label = "extract_no_rim_refine", "the same without the rim-circle refinement"
        timed(other_name, lambda: [model.extract(p, **other) for p in probs], n_frames)
    torch.set_num_threads(threads)

    # The whole path: two truths of `path_frames` frames rendered and detected by render_and_detect into a
    # scratch cache (worker start-up and tracing included, as in a Monte Carlo), and again with `short_frames`
    # each -- both at least MANY_FRAMES in all, so both start the same workers and trace the same network: the
    # difference is the steady rate of a long run, start-up excluded. The start-up (~30 s, and its jitter of
    # several seconds) is as long as 2 x 500 frames: long runs (the orbit's frames over again) keep that
    # jitter to a few per cent of the difference.
    from trn.sim.setup import MANY_FRAMES

    short_frames = max(int(short_frames), -(-MANY_FRAMES // 2))
    seconds = {}
    for n in (short_frames, path_frames):
        # truths of their own (a fresh token: never found cached), in the world's own cache (its tiles built)
        token = uuid.uuid4().hex
        orbit = (poses * (-(-n // len(poses))))[:n]
        jobs = [({"bench": j, "token": token}, orbit, np.zeros((n, 3))) for j in range(2)]
        start = time.perf_counter()
        render_and_detect(cfg, camera, jobs, progress=False)
        seconds[n] = time.perf_counter() - start
        for j in jobs:
            detections_path(cfg, j).unlink(missing_ok=True)
    rates["path"] = 2 * path_frames / seconds[path_frames]
    rates["path_steady"] = 2 * (path_frames - short_frames) / (seconds[path_frames] - seconds[short_frames])

    print(f"render + detect (mc_5km frames, detector={cfg.detector.checkpoint.split('/')[-2]}, {threads} cores)")
    print(f"  render alone, 1 core               {rates['render']:7.1f} frames/s")
    print(f"  network before (eager, {threads} threads)    {rates['network_before']:7.1f} frames/s")
    if "network_fp32" in rates:
        fp32 = rates["network_fp32"]
        print(f"  network alone, 1 core, fp32        {fp32:7.1f} frames/s   (channels-last, frozen trace)")
    how = {
        "int8": "int8 (trn.detect.quantize), frozen trace",
        "bf16": "a bfloat16 copy, channels-last, not traced",
    }.get(precision, "channels-last, frozen trace")
    vs = f", {rates['network'] / rates['network_fp32']:.2f}x fp32" if "network_fp32" in rates else ""
    print(f"  network alone, 1 core, {precision}        {rates['network']:7.1f} frames/s   ({how}{vs})")
    ratio = rates["extract"] / rates[other_name]
    print(f"  extraction alone, 1 core           {rates['extract']:7.1f} frames/s   ({ratio:.2f}x {other_label}: "
          f"{rates[other_name]:.1f})")  # fmt: skip
    print(f"  render + detect, {threads} processes      {rates['path']:7.1f} frames/s   (2 x {path_frames} frames, "
          f"worker start-up included; 2 x {short_frames}: {seconds[short_frames]:.0f} s)")  # fmt: skip
    vs_net, vs_target = rates["path_steady"] / rates["network_before"], rates["path_steady"] / TARGET_FRAMES_S
    print(f"  render + detect, steady               {rates['path_steady']:7.1f} frames/s   = {vs_net:.2f}x the network "
          f"before alone, {vs_target:.2f}x the {TARGET_FRAMES_S:g} frames/s target")  # fmt: skip
    return {f"{k}_frames_s": v for k, v in rates.items()}


def _tensor(image):
    from trn.detect.datasets import to_tensors

    return to_tensors(image)["image"]
