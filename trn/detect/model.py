"""The LightningModule: U-Net++ rim/center segmentation trained with BCE-with-logits + Dice (equal
weights, the paper's loss), Adam; and loading a saved detector back for inference.

Two heads: `masks` (the paper's two outputs: rim and center masks, ellipses fitted by
`trn.detect.extract`) and `centernet` (three outputs: the rim mask, a Gaussian centre heatmap trained with
CenterNet's penalty-reduced focal loss, and the log-radius, read at heatmap peaks by `trn.detect.peaks`),
the head trained on domain-randomised scenes (`trn.detect.scenes`) for real images."""

from __future__ import annotations

import logging
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytorch_lightning as pl
import torch
import torch.nn.functional as F

from trn.detect.datasets import to_tensors
from trn.detect.extract import extract_craters
from trn.detect.network import build_unetpp
from trn.detect.peaks import extract_peaks

log = logging.getLogger(__name__)


def dice_loss(logits: torch.Tensor, target: torch.Tensor, eps: float = 1.0) -> torch.Tensor:
    """Soft Dice over each channel of each image, averaged (multilabel, from logits)."""
    p = torch.sigmoid(logits)
    inter = (p * target).sum(dim=(2, 3))
    denom = p.sum(dim=(2, 3)) + target.sum(dim=(2, 3))
    return (1.0 - (2.0 * inter + eps) / (denom + eps)).mean()


def centernet_loss(
    logits: torch.Tensor,
    target: torch.Tensor,
    heat_loss: str = "bce_dice",
    alpha: float = 2.0,
    beta: float = 4.0,
    rim_weight: float = 1.0,
    radius_weight: float = 1.0,
    offset_weight: float = 0.5,
) -> torch.Tensor:
    """Loss of the centernet head. `target` is (B, 6, H, W): rim, heat, log-radius, loss weight (0 around
    ambiguous craters). Heat (channel 1): `bce_dice` -- BCE-with-logits (x10, weighted) + Dice against the
    Gaussian target, the paper's loss pair, which on these scenes sharpens peaks several times faster than
    -- `focal`: CenterNet's penalty-reduced focal loss (positives: target local maxima above 0.5, normalised
    by their number). Rim (channel 0): BCE + Dice. Log-radius (channel 2): L1 weighted by the heat target.
    With the centre-offset outputs (logits channels 3-4, a net built with `center_offset`): their L1 to the
    target's dx, dy (channels 4-5, pixels), weighted as the log-radius."""
    rim_t, heat_t, logr_t, weight = target[:, 0:1], target[:, 1:2], target[:, 2:3], target[:, 3:4]
    if heat_loss == "focal":
        p = torch.sigmoid(logits[:, 1:2]).clamp(1e-4, 1 - 1e-4)
        pos = ((heat_t >= F.max_pool2d(heat_t, 3, stride=1, padding=1)) & (heat_t > 0.5)).float()
        pos_loss = -((1 - p) ** alpha * torch.log(p) * pos).sum()
        neg_loss = -((1 - heat_t) ** beta * p**alpha * torch.log(1 - p) * (1 - pos) * weight).sum()
        heat = (pos_loss + neg_loss) / pos.sum().clamp(min=1.0)
    elif heat_loss == "bce_dice":
        bce = F.binary_cross_entropy_with_logits(logits[:, 1:2], heat_t, reduction="none")
        heat = 10.0 * (bce * weight).mean() + dice_loss(logits[:, 1:2], heat_t)
    else:
        raise ValueError(f"model.heat_loss={heat_loss!r}: expected 'bce_dice' or 'focal'")
    rim = F.binary_cross_entropy_with_logits(logits[:, 0:1], rim_t) + dice_loss(logits[:, 0:1], rim_t)
    w = heat_t * (heat_t > 0.2)
    radius = (w * (logits[:, 2:3] - logr_t).abs()).sum() / w.sum().clamp(min=1.0)
    loss = heat + rim_weight * rim + radius_weight * radius
    if logits.shape[1] >= 5:
        if target.shape[1] < 6:
            raise ValueError(f"a centre-offset head needs targets with dx, dy (6 channels); got {target.shape[1]}")
        offset = (w * (logits[:, 3:5] - target[:, 4:6]).abs()).sum() / (2 * w.sum().clamp(min=1.0))
        loss = loss + offset_weight * offset
    return loss


class CraterDetector(pl.LightningModule):
    def __init__(
        self,
        encoder: str = "tu-mobilenetv3_small_100",
        decoder_channels: Sequence[int] = (64, 32, 16, 8, 8),
        encoder_weights: str | None = None,
        allow_download: bool = False,
        lr: float = 1e-3,
        bce_weight: float = 1.0,
        dice_weight: float = 1.0,
        cosine: bool = True,
        center_target: str = "disk",
        center_loss: str = "dice",
        optimizer: str = "adam",
        weight_decay: float = 0.0,
        scheduler: str | None = None,
        plateau_patience: int = 5,
        head: str = "masks",
        heat_loss: str = "bce_dice",
        center_offset: bool = False,
        offset_weight: float = 0.5,
        head_lr_scale: float = 1.0,
    ):
        super().__init__()
        # Plain types only (not Hydra's ListConfig), so checkpoints load with torch.load(weights_only=True).
        decoder_channels = [int(c) for c in decoder_channels]
        self.save_hyperparameters(
            {
                "encoder": str(encoder),
                "decoder_channels": decoder_channels,
                "encoder_weights": None if encoder_weights is None else str(encoder_weights),
                "allow_download": bool(allow_download),
                "lr": float(lr),
                "bce_weight": float(bce_weight),
                "dice_weight": float(dice_weight),
                "cosine": bool(cosine),
                "center_target": str(center_target),
                "center_loss": str(center_loss),
                "optimizer": str(optimizer),
                "weight_decay": float(weight_decay),
                "scheduler": None if scheduler is None else str(scheduler),
                "plateau_patience": int(plateau_patience),
                "head": str(head),
                "heat_loss": str(heat_loss),
                "center_offset": bool(center_offset),
                "offset_weight": float(offset_weight),
                "head_lr_scale": float(head_lr_scale),
            }  # fmt: skip
        )
        if center_loss not in ("dice", "smooth_l1"):
            raise ValueError(f"model.center_loss={center_loss!r}: expected 'dice' or 'smooth_l1'")
        if optimizer not in ("adam", "adamw"):
            raise ValueError(f"model.optimizer={optimizer!r}: expected 'adam' or 'adamw'")
        if scheduler not in (None, "cosine", "plateau"):
            raise ValueError(f"model.scheduler={scheduler!r}: expected null, 'cosine' or 'plateau'")
        if head not in ("masks", "centernet"):
            raise ValueError(f"model.head={head!r}: expected 'masks' or 'centernet'")
        if center_offset and head != "centernet":
            raise ValueError("model.center_offset=true needs model.head=centernet (the offset is read at heat peaks)")
        # centernet: rim, heat, log-radius (+ dx, dy: the pixel-to-centre offset, with center_offset)
        classes = (5 if center_offset else 3) if head == "centernet" else 2
        self.net = build_unetpp(encoder, decoder_channels, encoder_weights, allow_download, classes=classes)
        if head == "centernet":  # heat starts at p = 0.1 (CenterNet's prior), not 0.5: background dominates
            with torch.no_grad():
                self.net.segmentation_head[0].bias[1] = -2.19

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.net(image)

    def loss(self, logits: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        if self.hparams.get("head", "masks") == "centernet":
            return centernet_loss(logits, mask, self.hparams.get("heat_loss", "focal"),
                                  offset_weight=self.hparams.get("offset_weight", 0.5))  # fmt: skip
        if self.hparams.get("center_loss", "dice") == "smooth_l1":
            # The challenge variant: BCE on the rim edge, Smooth L1 on the center heatmap's probabilities.
            rim = F.binary_cross_entropy_with_logits(logits[:, :1], mask[:, :1])
            heat = F.smooth_l1_loss(torch.sigmoid(logits[:, 1:]), mask[:, 1:], beta=0.1)
            return self.hparams.bce_weight * rim + self.hparams.dice_weight * 10.0 * heat
        bce = F.binary_cross_entropy_with_logits(logits, mask)
        return self.hparams.bce_weight * bce + self.hparams.dice_weight * dice_loss(logits, mask)

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        loss = self.loss(self(batch["image"]), batch["mask"])
        self.log("train_loss", loss, prog_bar=True, on_step=True, on_epoch=True, batch_size=len(batch["image"]))
        return loss

    def validation_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        loss = self.loss(self(batch["image"]), batch["mask"])
        self.log("val_loss", loss, prog_bar=True, on_epoch=True, batch_size=len(batch["image"]))
        return loss

    def configure_optimizers(self):
        hp = self.hparams
        # head_lr_scale: the output convolution's learning rate over the rest's -- outputs grown from zero
        # (the centre offset) learn at the trunk's rate only slowly. One group when 1, so that runs saved
        # before it resume (task.resume_from: their optimizer state has one group)
        groups = self.parameters()
        if hp.get("head_lr_scale", 1.0) != 1.0:
            head = list(self.net.segmentation_head.parameters())
            ids = {id(p) for p in head}
            groups = [{"params": [p for p in self.parameters() if id(p) not in ids]},
                      {"params": head, "lr": hp.lr * hp["head_lr_scale"]}]  # fmt: skip
        if hp.get("optimizer", "adam") == "adamw":
            opt = torch.optim.AdamW(groups, lr=hp.lr, weight_decay=hp.get("weight_decay", 0.0))
        else:
            opt = torch.optim.Adam(groups, lr=hp.lr, weight_decay=hp.get("weight_decay", 0.0))
        scheduler = hp.get("scheduler") or ("cosine" if hp.cosine else None)
        if scheduler == "plateau":
            sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, mode="min", factor=0.5,
                                                               patience=hp.get("plateau_patience", 5))  # fmt: skip
            return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "monitor": "val_loss", "interval": "epoch"}}
        if scheduler != "cosine" or self.trainer is None or not self.trainer.estimated_stepping_batches:
            return opt
        steps = int(self.trainer.estimated_stepping_batches)
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, steps))
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step"}}

    @property
    def head(self) -> str:
        return self.hparams.get("head", "masks")

    @property
    def has_offset(self) -> bool:
        return bool(self.hparams.get("center_offset", False))

    def load_weights_from(self, other: CraterDetector) -> None:
        """Fine-tune start: `other`'s weights (same encoder and decoder). A centernet net without the offset
        outputs fills the first three of this one's; the two offset outputs start at zero (offset 0: the
        heat peak's own centre), so the fine-tune begins where `other` stands."""
        state = other.net.state_dict()
        if self.has_offset and not other.has_offset and other.head == "centernet":
            own = self.net.state_dict()
            for key in ("segmentation_head.0.weight", "segmentation_head.0.bias"):
                grown = torch.zeros_like(own[key])
                grown[:3] = state[key]
                state[key] = grown
        self.net.load_state_dict(state)

    def __getstate__(self):  # the traced inference nets do not pickle (and are rebuilt on first use)
        state = super().__getstate__() if hasattr(super(), "__getstate__") else self.__dict__.copy()
        state = dict(state)
        state.pop("_inference_cache", None)
        state.pop("_int8", None)
        state.pop("_bf16", None)
        return state

    #: Trace and freeze the network for inference (`inference_net`): ~5 s per input shape, so it pays off
    #: over hundreds of images (the Monte Carlo's frames: `detector.frozen_inference`), not in a quick call.
    frozen_inference: bool = False

    def inference_net(self, batch: torch.Tensor):
        """The network as inference runs it. On the CPU: channels-last memory (the depthwise and small-channel
        convolutions of this net run ~1.8x faster so) and, with `frozen_inference`, a frozen TorchScript trace
        (batch norms folded into the convolutions, convolution + activation fused: ~1.4x more), traced once
        per input shape and weight version -- a training step's in-place update invalidates it. Same outputs
        to ~1e-5; `python -m trn.bench frames` measures it. Elsewhere, or if tracing fails: the module. With
        `use_int8` or `use_bf16`, that copy instead (a bf16 copy is not traced)."""
        if batch.device.type != "cpu":
            return self.net, batch
        int8 = self.__dict__.get("_int8")
        if int8 is not None:  # trn.detect.quantize: contiguous memory runs its int8 kernels faster
            batch = batch.contiguous()
            return self._frozen(int8, batch, "int8"), batch
        batch = batch.contiguous(memory_format=torch.channels_last)
        bf16 = self.__dict__.get("_bf16")
        if bf16 is not None:  # a bfloat16 copy of the weights (`use_bf16`): the CPU's bf16 units
            return bf16, batch.to(torch.bfloat16)
        net = self.net
        if not self.__dict__.get("_channels_last"):  # converted once, not every batch
            net.to(memory_format=torch.channels_last)
            self.__dict__["_channels_last"] = True
        if not self.frozen_inference:
            return net, batch
        return self._frozen(net, batch, "fp32"), batch

    def use_int8(self, qnet) -> None:
        """Run inference on the CPU through `qnet`, the int8 network of this one (trn.detect.quantize), or
        back on the float network (None)."""
        self.__dict__["_int8"] = qnet
        self.__dict__.pop("_inference_cache", None)

    def use_bf16(self, on: bool = True) -> None:
        """Run inference on the CPU through a bfloat16 copy of the network (its weights rounded to 8 bits of
        mantissa; activations in bf16, the maps returned as float32), or back on the float network. A copy,
        so that training and the float network keep their weights; rebuilt by calling this again."""
        if on:
            import copy

            net = copy.deepcopy(self.net).eval().to(torch.bfloat16).to(memory_format=torch.channels_last)
            self.__dict__["_bf16"] = net
        else:
            self.__dict__.pop("_bf16", None)

    def _frozen(self, net, batch: torch.Tensor, kind: str):
        """`net` traced on `batch`'s shape and frozen, once per shape and weight version (with
        `frozen_inference`; else `net` itself)."""
        if not self.frozen_inference:
            return net
        versions = tuple(p._version for p in self.net.parameters())
        cache = self.__dict__.setdefault("_inference_cache", {})
        if cache.get("versions") != versions:
            cache.clear()
            cache["versions"] = versions
        key = (kind, *batch.shape)
        if key not in cache:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # torch.jit's deprecation notice: the fallback below covers it
                    cache[key] = torch.jit.freeze(torch.jit.trace(net.eval(), batch))
            except Exception as err:  # noqa: BLE001 -- any tracing failure: run the module as it is
                log.warning("frozen trace of the detector failed (%s): running it unfrozen", err)
                cache[key] = net
        return cache[key]

    def _maps(self, batch: torch.Tensor) -> torch.Tensor:
        net, batch = self.inference_net(batch)
        out = net(batch).float()
        if self.head == "centernet":
            return torch.cat([torch.sigmoid(out[:, :2]), out[:, 2:]], dim=1)
        return torch.sigmoid(out)

    @torch.no_grad()
    def probabilities(self, images: list[np.ndarray], batch_size: int = 8, tta: str = "none"):
        """Per grey uint8 image, batch by batch: rim and center probability maps (2, H, W) float32 (masks
        head), or rim, centre heat and log-radius (3, H, W) (centernet head; + dx, dy (5, H, W) with its
        centre-offset outputs).

        tta (test-time augmentation): "none", "rot180" (the mean of the image's maps and its half-turned copy's,
        turned back: 2x the work; it cancels any constant centre offset the network has in its own frame, in x
        and y), "hflip" (with its left-right mirror image: 2x; it cancels a constant offset in x alone, and any
        x offset that follows the sun's north-south part), "flips" (the mean of the maps of the image and its
        three mirror images, un-mirrored: 4x) or "dihedral" (also the four transposed ones: 8x). The training
        draws any sun azimuth and flips, so every mirror image is a fair sample; the mean is a cheap ensemble."""
        check_tta(tta)
        self.eval()
        for start in range(0, len(images), batch_size):
            batch = torch.stack([to_tensors(im)["image"] for im in images[start : start + batch_size]])
            batch = batch.to(self.device)
            out = 0.0
            for transpose, flip in TTA_VIEWS[tta]:
                view = batch.transpose(-1, -2) if transpose else batch
                view = view.flip(flip) if flip else view
                maps = self._maps(view.contiguous())
                if flip:
                    maps = maps.flip(flip)
                    if maps.shape[1] == 5:  # a mirrored view's offset points the other way along that axis
                        maps = maps * _mirror_signs(flip, maps)
                if transpose:
                    maps = maps.transpose(-1, -2)
                    if maps.shape[1] == 5:  # a transposed view's dx is the image's dy
                        maps = maps[:, [0, 1, 2, 4, 3]]
                out = out + maps
            yield from (out / len(TTA_VIEWS[tta])).cpu().numpy()

    def detect(self, images: list[np.ndarray], batch_size: int = 8, tta: str = "none", **extraction) -> list:
        """Detections (DataFrames of x, y, a, b, theta_deg, score) for grey uint8 images."""
        return [self.extract(p, **extraction) for p in self.probabilities(images, batch_size, tta)]

    def extract(self, maps: np.ndarray, **extraction):
        """One image's detections from its maps (`probabilities`), by this head's extractor."""
        if self.head == "centernet":
            return extract_peaks(maps[1], maps[2], rim=maps[0], offset=maps[3:5] if len(maps) == 5 else None,
                                 **extraction)  # fmt: skip
        return extract_craters(maps[0], maps[1], **extraction)


#: Test-time augmentation views: (transpose, flipped dims) -- each undone on the maps in reverse order.
TTA_VIEWS = {
    "none": [(False, ())],
    "rot180": [(False, ()), (False, (-2, -1))],
    "hflip": [(False, ()), (False, (-1,))],
    "flips": [(False, ()), (False, (-1,)), (False, (-2,)), (False, (-2, -1))],
    "dihedral": [(t, f) for t in (False, True) for f in ((), (-1,), (-2,), (-2, -1))],
}


def _mirror_signs(flip: tuple, maps: torch.Tensor) -> torch.Tensor:
    """(1, 5, 1, 1) signs that undo a mirror along `flip`'s dims on the offset channels (3: dx, 4: dy)."""
    signs = torch.ones(1, 5, 1, 1, dtype=maps.dtype, device=maps.device)
    if -1 in flip:
        signs[:, 3] = -1
    if -2 in flip:
        signs[:, 4] = -1
    return signs


def check_tta(tta: str) -> None:
    if tta not in TTA_VIEWS:
        raise ValueError(f"detector.tta={tta!r}: expected one of {sorted(TTA_VIEWS)}")


def export_detector(model: CraterDetector, path: str | Path) -> Path:
    """The weights and hyper-parameters alone (no optimizer state): the file trn ships and loads."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": model.state_dict(), "hyper_parameters": dict(model.hparams)}, path)
    return path


def load_detector(path: str | Path) -> CraterDetector:
    """A detector saved by `train_detector` (a Lightning checkpoint), loaded as weights only; a file of
    another architecture or a damaged one gets an error that names it."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such detector checkpoint")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise ValueError(f"{path}: not a readable weights-only checkpoint ({type(exc).__name__}: {exc})") from exc
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "hyper_parameters" not in ckpt:
        raise ValueError(f"{path}: not a trn detector checkpoint (no state_dict / hyper_parameters)")
    hp = dict(ckpt["hyper_parameters"])
    hp["encoder_weights"] = None  # the checkpoint carries all weights
    model = CraterDetector(**hp)
    try:
        model.load_state_dict(ckpt["state_dict"])
    except RuntimeError as exc:
        raise ValueError(f"{path}: weights do not fit a U-Net++ with encoder {hp.get('encoder')!r}: {exc}") from exc
    return model.eval()
