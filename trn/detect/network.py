"""Building the U-Net++ (segmentation-models-pytorch), with encoder weights only from local caches."""

from __future__ import annotations

import socket
from collections.abc import Sequence

import torch

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


class EncoderWeightsUnavailable(RuntimeError):
    """Pretrained encoder weights were asked for and cannot be had on this machine."""


def build_unetpp(
    encoder: str,
    decoder_channels: Sequence[int] = (64, 32, 16, 8, 8),
    encoder_weights: str | None = None,
    allow_download: bool = False,
    classes: int = 2,
) -> torch.nn.Module:
    """U-Net++ with 3 input channels and `classes` outputs (2: rim, center logits; 3: + log-radius).

    `encoder_weights` (e.g. "imagenet") are loaded from the local Hugging Face / torch hub caches only,
    unless allow_download: trn never reaches for the network at run time, and says so instead of
    hanging when the weights are not there.
    """
    import segmentation_models_pytorch as smp

    kwargs = dict(encoder_name=encoder, in_channels=3, classes=classes, decoder_channels=tuple(decoder_channels))
    if encoder_weights is None:
        return smp.UnetPlusPlus(encoder_weights=None, **kwargs)
    import huggingface_hub.constants as hf_constants

    offline, timeout = hf_constants.HF_HUB_OFFLINE, socket.getdefaulttimeout()
    hf_constants.HF_HUB_OFFLINE = not allow_download
    socket.setdefaulttimeout(10.0)
    try:
        return smp.UnetPlusPlus(encoder_weights=encoder_weights, **kwargs)
    except Exception as exc:
        raise EncoderWeightsUnavailable(
            f"model.encoder_weights={encoder_weights!r} for encoder {encoder!r}: the weights are not in the "
            f"local caches (~/.cache/huggingface, ~/.cache/torch) and trn does not download at run time "
            f"({type(exc).__name__}: {str(exc)[:200]}). Copy them there, set model.allow_download=true on a "
            "machine with internet, or train from scratch with model.encoder_weights=null."
        ) from exc
    finally:
        hf_constants.HF_HUB_OFFLINE = offline
        socket.setdefaulttimeout(timeout)
