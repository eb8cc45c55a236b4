#!/usr/bin/python3
"""Converts the published MS-AFF TorchScript archives into ONNX files that OpenCV 4.6 DNN loads.

    /usr/bin/python3 tools/models/convert_torchscript.py MODEL_DIR --out OUT_DIR [--tile 512]

MODEL_DIR holds *FEATURES*.pt and *DECISION_NET*.pt (the authors' MicMac integration). OUT_DIR
receives features.onnx, mlp.onnx, model.json (what `dimkit match/stereo --model` reads) and
reference outputs computed by TorchScript for dimkit's tests: reference/image.f32 (a test image),
reference/features.f32 (its features), reference/pairs.f32 and reference/similarities.f32 (MLP
inputs and outputs). Every .f32 is raw little-endian float32; model.json gives the shapes.

Why a rewrite and not torch.onnx.export of the archive: the scripted forward pads to a multiple
of 8 with size-dependent control flow, which neither the exporter nor OpenCV 4.6 accepts. A plain
nn.Module with the same submodule names loads the archive's state_dict strictly and computes the
same output (checked below, on an input the archive does not pad); it is exported at one fixed
tile size with scale-factor interpolation, and the Identity nodes the exporter puts on the shared
first convolution's weights are replaced by copies of those weights (OpenCV 4.6 rejects them).
Uses Debian's python3-torch and python3-onnx; the weights stay the authors': never commit OUT_DIR.
"""
import argparse
import hashlib
import json
import os
import sys

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F


def conv_bn(cin, cout, k):
    return nn.Sequential(nn.Conv2d(cin, cout, k, 1, k // 2, bias=False), nn.BatchNorm2d(cout))


class ResBlock(nn.Module):
    """conv-BN-ReLU, conv-BN, plus a 1x1 conv-BN shortcut; no ReLU after the sum."""

    def __init__(self, cin, cout, shortcut):
        super().__init__()
        self.conv1 = nn.Sequential(conv_bn(cin, cout, 3), nn.ReLU())
        self.conv2 = conv_bn(cout, cout, 3)
        if shortcut:
            self.downsample = conv_bn(cin, cout, 1)
        else:
            self.downsample = None

    def forward(self, x):
        out = self.conv2(self.conv1(x))
        return out + (self.downsample(x) if self.downsample is not None else x)


class Fuser(nn.Module):
    """Attentional fusion: w = sigmoid(L(X + Y) + G(X + Y)), out = X w + Y (1 - w)."""

    def __init__(self, c=64, r=16):
        super().__init__()
        self.local_attention = nn.Sequential(conv_bn(c, r, 1), nn.ReLU(), conv_bn(r, c, 1))
        self.global_attention = nn.Sequential(conv_bn(c, r, 1), nn.ReLU(), conv_bn(r, c, 1))

    def forward(self, x, y):
        a = x + y
        w = torch.sigmoid(self.local_attention(a) + self.global_attention(a))
        return x * w + y * (1 - w)


class MsAffFeatures(nn.Module):
    def __init__(self):
        super().__init__()
        self.firstconv = nn.Sequential(conv_bn(1, 32, 3), nn.ReLU(), conv_bn(32, 32, 3), nn.ReLU(),
                                       conv_bn(32, 32, 3), nn.ReLU())

        def layer():
            return nn.Sequential(ResBlock(32, 64, True), ResBlock(64, 64, self._shortcut(1)),
                                 ResBlock(64, 64, self._shortcut(2)))
        self.layer1, self.layer2, self.layer3, self.layer4 = layer(), layer(), layer(), layer()
        self.MultiScaleFeatureFuser3_4 = Fuser()
        self.MultiScaleFeatureFuser2_3_4 = Fuser()
        self.MultiScaleFeatureFuser1_2_3_4 = Fuser()
        self.common = nn.Sequential(conv_bn(64, 64, 3), nn.ReLU(), conv_bn(64, 64, 3), nn.ReLU(),
                                    nn.Conv2d(64, 64, 3, 1, 1, bias=False))

    shortcuts = {}

    def _shortcut(self, i):
        return MsAffFeatures.shortcuts.get(i, False)

    def forward(self, x):
        # Fixed input size, a multiple of 8: the archive's padding is a no-op there, and
        # scale factors (not sizes) keep Shape nodes out of the ONNX graph.
        def down(t, s):
            return F.interpolate(t, scale_factor=s, mode="bilinear", align_corners=False)
        x1 = self.layer1(self.firstconv(x))
        x2 = self.layer2(self.firstconv(down(x, 0.5)))
        x3 = self.layer3(self.firstconv(down(x, 0.25)))
        x4 = self.layer4(self.firstconv(down(x, 0.125)))
        x34 = self.MultiScaleFeatureFuser3_4(x3, down(x4, 2.0))
        x234 = self.MultiScaleFeatureFuser2_3_4(x2, down(x34, 2.0))
        xall = self.MultiScaleFeatureFuser1_2_3_4(x1, down(x234, 2.0))
        return self.common(xall)


class Decision(nn.Module):
    def __init__(self):
        super().__init__()
        self.fl_blocks = nn.Sequential(nn.Linear(128, 384), nn.ReLU(), nn.Linear(384, 384), nn.ReLU(),
                                       nn.Linear(384, 384), nn.ReLU(), nn.Linear(384, 1))

    def forward(self, x):  # x: N x 128, the reference then the query features
        return self.fl_blocks(x)


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def fix_identity_initializers(path):
    """Replaces Identity nodes whose input is an initializer by a copy of that initializer."""
    import onnx
    from onnx import numpy_helper
    model = onnx.load(path)
    g = model.graph
    inits = {i.name: i for i in g.initializer}
    keep, added = [], 0
    for node in g.node:
        if node.op_type == "Identity" and node.input[0] in inits:
            t = numpy_helper.to_array(inits[node.input[0]])
            g.initializer.append(numpy_helper.from_array(t.copy(), node.output[0]))
            added += 1
        else:
            keep.append(node)
    del g.node[:]
    g.node.extend(keep)
    onnx.checker.check_model(model)
    onnx.save(model, path)
    return added


def write_f32(path, array):
    np.ascontiguousarray(array, dtype="<f4").tofile(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model_dir")
    ap.add_argument("--out", required=True)
    ap.add_argument("--tile", type=int, default=768, help="ONNX input size (multiple of 8)")
    ap.add_argument("--overlap", type=int, default=96,
                    help="pixels discarded at each tile side by the tiled inference: the receptive "
                         "field lies between 64 (tiles differ by 0.11) and 96 (identical)")
    a = ap.parse_args()
    if a.tile % 8 or a.tile <= 2 * a.overlap:
        sys.exit(f"convert_torchscript: --tile must be a multiple of 8 larger than 2 x --overlap, got {a.tile}")
    names = os.listdir(a.model_dir) if os.path.isdir(a.model_dir) else []
    feat = [n for n in names if "FEATURES" in n and n.endswith(".pt")]
    dec = [n for n in names if "DECISION" in n and n.endswith(".pt")]
    if len(feat) != 1 or len(dec) != 1:
        sys.exit(f"convert_torchscript: {a.model_dir}: expected one *FEATURES*.pt and one *DECISION*.pt, found {names}")
    feat_path, dec_path = os.path.join(a.model_dir, feat[0]), os.path.join(a.model_dir, dec[0])
    torch.set_grad_enabled(False)
    ts_feat = torch.jit.load(feat_path, map_location="cpu").eval()
    ts_dec = torch.jit.load(dec_path, map_location="cpu").eval()

    # Which residual blocks have a shortcut: read from the archive's keys.
    sd = ts_feat.state_dict()
    for i in (1, 2):
        MsAffFeatures.shortcuts[i] = f"layer1.{i}.downsample.0.weight" in sd
    net = MsAffFeatures().eval()
    net.load_state_dict(sd, strict=True)
    mlp = Decision().eval()
    mlp.load_state_dict(ts_dec.state_dict(), strict=True)

    # The rewrite against the archive, on an input size the archive does not pad.
    g = torch.Generator().manual_seed(0)
    probe = torch.rand(1, 1, 320, 320, generator=g)
    d = (net(probe) - ts_feat(probe)).abs().max().item()
    if d > 1e-5:
        sys.exit(f"convert_torchscript: the rewritten network differs from the archive by {d}")
    pairs = torch.randn(64, 128, generator=g)
    # The archive's decision net takes a C x 1 x 1 x N cube (it permutes to 1 x 1 x N x C).
    dm = (mlp(pairs).squeeze(1) - ts_dec(pairs.t().reshape(128, 1, 1, 64)).reshape(-1)).abs().max().item()
    if dm > 1e-5:
        sys.exit(f"convert_torchscript: the rewritten decision net differs from the archive by {dm}")

    os.makedirs(os.path.join(a.out, "reference"), exist_ok=True)
    fpath, mpath = os.path.join(a.out, "features.onnx"), os.path.join(a.out, "mlp.onnx")
    torch.onnx.export(net, torch.zeros(1, 1, a.tile, a.tile), fpath, opset_version=11,
                      input_names=["image"], output_names=["features"], do_constant_folding=True)
    fixed = fix_identity_initializers(fpath)
    torch.onnx.export(mlp, torch.zeros(1, 128), mpath, opset_version=11, input_names=["pair"],
                      output_names=["logit"], do_constant_folding=True)
    fix_identity_initializers(mpath)

    # Reference outputs from TorchScript: a textured test image of one tile, its features, and
    # MLP logits of feature pairs (half matching: the same pixel's features; half not).
    yy, xx = np.mgrid[0:a.tile, 0:a.tile].astype(np.float64)
    rng = np.random.default_rng(1)
    img = (128 + 60 * np.sin(xx / 7.0) * np.cos(yy / 11.0) + 40 * np.sin((xx + 2 * yy) / 23.0)
           + rng.normal(0, 8, xx.shape)).clip(0, 255).astype(np.float32)
    x = torch.from_numpy((img / 255.0 - 0.4357) / 0.1952).float().reshape(1, 1, a.tile, a.tile)
    ref_feat = ts_feat(x)[0].numpy()
    c = ref_feat.shape[0]
    idx = rng.integers(0, a.tile, size=(32, 4))
    p = [np.concatenate([ref_feat[:, i, j], ref_feat[:, i, j]]) for i, j, _, _ in idx[:16]]
    p += [np.concatenate([ref_feat[:, i, j], ref_feat[:, k, l]]) for i, j, k, l in idx[16:]]
    p = np.stack(p).astype(np.float32)
    logits = ts_dec(torch.from_numpy(p).t().reshape(128, 1, 1, len(p))).reshape(-1).numpy()
    write_f32(os.path.join(a.out, "reference", "image.f32"), img)
    write_f32(os.path.join(a.out, "reference", "features.f32"), ref_feat)
    write_f32(os.path.join(a.out, "reference", "pairs.f32"), p)
    write_f32(os.path.join(a.out, "reference", "similarities.f32"), 1 / (1 + np.exp(-logits)))

    model = {
        "name": "MS-AFF (Chebbi et al., DeepSim-Nets), aerial weights",
        "features": "features.onnx",
        "mlp": "mlp.onnx",
        "feature_dim": c,
        "tile": a.tile,
        "overlap": a.overlap,
        "pad_multiple": 8,
        "input": {"scale": 1 / 255.0, "mean": 0.4357, "std": 0.1952},
        "mlp_layers": [128, 384, 384, 384, 1],
        "reference": {"image": "reference/image.f32", "image_shape": [a.tile, a.tile],
                      "features": "reference/features.f32", "features_shape": [c, a.tile, a.tile],
                      "pairs": "reference/pairs.f32", "pairs_shape": [len(p), 2 * c],
                      "similarities": "reference/similarities.f32"},
        "converted_from": {feat[0]: sha256(feat_path), dec[0]: sha256(dec_path)},
        "checks": {"rewrite_vs_torchscript_features": d, "rewrite_vs_torchscript_mlp": dm,
                   "identity_initializers_replaced": fixed},
    }
    tmp = os.path.join(a.out, "model.json.tmp")
    with open(tmp, "w") as f:
        json.dump(model, f, indent=2)
    os.replace(tmp, os.path.join(a.out, "model.json"))
    print(f"convert_torchscript: {a.out}/model.json (features {c}-d at {a.tile}x{a.tile}, "
          f"rewrite = archive to {max(d, dm):.1e})")


if __name__ == "__main__":
    main()
