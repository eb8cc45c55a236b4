#!/usr/bin/python3
"""Trains dimkit's own similarity model on pairs from `dimkit export-pairs`, on the CPU.

    /usr/bin/python3 tools/train/train.py PAIRS_DIR [PAIRS_DIR ...] --out MODEL_DIR

A compact MS-AFF-like feature network (a shared stem, three scales with residual blocks, gated
attention fusion coarse to fine, 64-dimensional output) learns from dense samples along the
epipolar rows: for each known, visible left pixel the positive is the right feature at u - d and
the negative at u - d +/- U[1, 4] px (drawn afresh for every batch), with a triplet loss on the
cosine similarity (margin 0.3); left pixels that the right image does not see (occlusion 1) are
pushed away from two such negatives. Then the decision MLP is trained on the frozen features with
a binary cross-entropy where hidden pixels only count as non-matches.

MODEL_DIR receives features.onnx and mlp.onnx (ONNX opset 11, loadable by OpenCV 4.6 DNN),
model.json in the form `dimkit match/stereo --model` reads, reference outputs for dimkit's tests,
config.json and train.log. Debian's python3-torch, python3-onnx and python3-numpy only.
"""
import argparse
import csv
import json
import math
import os
import random
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from tiff import TiffError, read_tiff  # noqa: E402

MEAN, STD = 0.4357, 0.1952  # input normalisation (as MS-AFF: x / 255, then (x - mean) / std)


class DatasetError(ValueError):
    pass


# ---------------------------------------------------------------------------------------------
# Data
# ---------------------------------------------------------------------------------------------

class Tile:
    def __init__(self, folder):
        self.folder = folder
        try:
            self.left = read_tiff(os.path.join(folder, "left.tif"))
            self.right = read_tiff(os.path.join(folder, "right.tif"))
            self.disparity = read_tiff(os.path.join(folder, "disparity.tif")).astype(np.float32)
            self.occlusion = read_tiff(os.path.join(folder, "occlusion.tif"))
        except FileNotFoundError as e:
            raise DatasetError(f"{folder}: missing {os.path.basename(e.filename)} (an interrupted export?)")
        except TiffError as e:
            raise DatasetError(str(e))
        shapes = {a.shape for a in (self.left, self.right, self.disparity, self.occlusion)}
        if len(shapes) != 1:
            raise DatasetError(f"{folder}: left, right, disparity and occlusion differ in size: {sorted(shapes)}")
        self.h, self.w = self.left.shape
        self.known = np.isfinite(self.disparity)


def load_dataset(dirs, crop_h, crop_w):
    """Every tile of every export folder, validated before any training time is spent."""
    tiles = []
    for d in dirs:
        index = os.path.join(d, "index.csv")
        if not os.path.isfile(index):
            raise DatasetError(f"{d}: no index.csv (not a `dimkit export-pairs` folder, or an interrupted export)")
        with open(index, newline="") as f:
            rows = list(csv.DictReader(f))
        need = {"pair", "tile", "width", "height", "valid_share"}
        if rows and not need <= set(rows[0]):
            raise DatasetError(f"{index}: expected columns {sorted(need)}, got {sorted(rows[0])}")
        if not rows:
            raise DatasetError(f"{index}: lists no tile (the export found no pair)")
        for r in rows:
            t = Tile(os.path.join(d, r["pair"], r["tile"]))
            t.group = d
            if (t.w, t.h) != (int(r["width"]), int(r["height"])):
                raise DatasetError(f"{t.folder}: {t.w}x{t.h} but index.csv says {r['width']}x{r['height']}")
            if t.h < crop_h or t.w < crop_w + 64 + 16:
                raise DatasetError(f"{t.folder}: {t.w}x{t.h} is smaller than the training crop "
                                   f"{crop_w + 80}x{crop_h} (export with a larger --tile, or pass a smaller --crop)")
            tiles.append(t)
    known = sum(int(t.known.sum()) for t in tiles)
    if known == 0:
        raise DatasetError(f"{', '.join(dirs)}: no tile holds a known disparity")
    return tiles, known


def _blur(img, sigma):
    """Separable Gaussian blur (reflect borders)."""
    r = max(1, int(3 * sigma + 0.5))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    p = np.pad(img, ((r, r), (r, r)), mode="reflect")
    p = sum(k[i] * p[:, i:i + img.shape[1]] for i in range(2 * r + 1))
    return sum(k[i] * p[i:i + img.shape[0], :] for i in range(2 * r + 1))


_DCT = np.array([[np.sqrt((1 if k == 0 else 2) / 8) * np.cos((2 * n + 1) * k * np.pi / 16) for n in range(8)]
                 for k in range(8)])


def _jpeg_like(img, q):
    """8x8 block DCT with coefficients quantised by q (1 + frequency), as JPEG does to texture."""
    h, w = img.shape[0] // 8 * 8, img.shape[1] // 8 * 8
    b = img[:h, :w].reshape(h // 8, 8, w // 8, 8).transpose(0, 2, 1, 3) - 128
    c = np.einsum("ij,abjk,lk->abil", _DCT, b, _DCT)
    step = q * (1 + np.add.outer(np.arange(8), np.arange(8)))
    c = np.round(c / step) * step
    b = np.einsum("ji,abjk,kl->abil", _DCT, c, _DCT) + 128
    out = img.copy()
    out[:h, :w] = b.transpose(0, 2, 1, 3).reshape(h, w)
    return out


def _bilinear(img, ys, xs):
    """img sampled at the grid ys x xs (fractional rows and columns, clamped to the image)."""
    y = np.clip(ys, 0, img.shape[0] - 1.001)
    x = np.clip(xs, 0, img.shape[1] - 1.001)
    y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
    a, b = (y - y0)[:, None], (x - x0)[None, :]
    f = img.astype(np.float32)
    v = (f[np.ix_(y0, x0)] * (1 - b) + f[np.ix_(y0, x0 + 1)] * b) * (1 - a) + \
        (f[np.ix_(y0 + 1, x0)] * (1 - b) + f[np.ix_(y0 + 1, x0 + 1)] * b) * a
    return np.clip(np.round(v), 0, 255).astype(np.uint8)


def radiometric(img, rng):
    """One image's radiometry, drawn independently for the left and the right view (so the
    network learns what real pairs differ by): gain, offset and gamma; a 12-bit product's path
    (values stretched to 12 bits, then back to 8 by dimkit's percentile rule, as satellite
    images reach the matcher); sensor noise; defocus blur; JPEG-like block quantisation."""
    x = img.astype(np.float64)
    x = np.clip(x * rng.uniform(0.6, 1.4) + rng.uniform(-25, 25), 0, 255)
    x = 255 * (x / 255) ** rng.uniform(0.6, 1.6)
    if rng.random() < 0.3:
        x12 = np.round(np.clip(x * rng.uniform(3, 16) + rng.uniform(0, 300), 0, 4095))
        lo, hi = np.percentile(x12, [0.5, 99.5])
        x = np.clip((x12 - lo) / max(hi - lo, 1) * 255, 0, 255)
    if rng.random() < 0.3:
        x = _blur(x, rng.uniform(0.5, 1.2))
    x = x + rng.normal(0, rng.uniform(0, 5), x.shape)
    if rng.random() < 0.25:
        x = _jpeg_like(np.clip(x, 0, 255), rng.uniform(2, 8))
    return np.clip(np.round(x), 0, 255).astype(np.uint8)


class Sampler:
    """Random crops of the left image with the right window that holds their matches."""

    def __init__(self, tiles, crop_h, crop_w, margin, rng, augment=False, balance=False, scale=None):
        self.tiles, self.h, self.w, self.m, self.rng = tiles, crop_h, crop_w, margin, rng
        self.augment = augment
        self.scale = scale  # (lowest, highest) zoom, or None
        self.weights = np.array([t.known.sum() for t in tiles], dtype=np.float64)
        if balance:
            # Every export folder (a dataset) weighs alike, whatever its number of known pixels.
            groups = {}
            for i, t in enumerate(tiles):
                groups.setdefault(t.group, []).append(i)
            for idx in groups.values():
                self.weights[idx] /= self.weights[idx].sum() * len(groups)
        self.weights /= self.weights.sum()

    def crop(self):
        for _ in range(200):
            t = self.tiles[self.rng.choice(len(self.tiles), p=self.weights)]
            if self.scale is not None and self.rng.random() < 0.5:
                out = self._scaled_crop(t, float(np.exp(self.rng.uniform(*np.log(self.scale)))))
                if out is None:
                    continue
                left, right, xr, occ = out
                if self.augment:
                    left, right = radiometric(left, self.rng), radiometric(right, self.rng)
                return left, right, xr, occ
            y0 = int(self.rng.integers(0, t.h - self.h + 1))
            x0 = int(self.rng.integers(0, t.w - self.w + 1))
            d = t.disparity[y0:y0 + self.h, x0:x0 + self.w]
            k = np.isfinite(d)
            if k.mean() < 0.3:
                continue
            s = int(np.floor(np.median(d[k])))
            rx0 = x0 - s - self.m
            rw = self.w + 2 * self.m
            if rx0 < 0 or rx0 + rw > t.w:
                continue
            xr = np.arange(self.w)[None, :] + x0 - d - rx0  # right-window column of each match
            left, right = t.left[y0:y0 + self.h, x0:x0 + self.w], t.right[y0:y0 + self.h, rx0:rx0 + rw]
            if self.augment:
                left, right = radiometric(left, self.rng), radiometric(right, self.rng)
            return left, right, xr, t.occlusion[y0:y0 + self.h, x0:x0 + self.w]
        raise DatasetError("no crop with enough known disparity found in 200 tries (tiles too small or too empty)")

    def _scaled_crop(self, t, s):
        """A crop of the pair zoomed by s (both views alike, so the pair stays epipolar and every
        disparity is multiplied by s): texture at other scales than the data's GSD, as a matcher
        meets at its pyramid levels and at other flying heights. Images are bilinear; disparity
        and occlusion nearest, so no disparity mixes across an edge. None when the zoomed window
        does not fit or holds too little truth."""
        hs, ws, ms = self.h / s, self.w / s, self.m / s
        if hs > t.h - 2 or ws + 2 * ms > t.w - 2:
            return None
        y0 = self.rng.uniform(0, t.h - hs - 1)
        x0 = self.rng.uniform(0, t.w - ws - 1)
        ys = y0 + (np.arange(self.h) + 0.5) / s - 0.5
        xs = x0 + (np.arange(self.w) + 0.5) / s - 0.5
        yi = np.clip(np.round(ys).astype(int), 0, t.h - 1)
        xi = np.clip(np.round(xs).astype(int), 0, t.w - 1)
        d = t.disparity[np.ix_(yi, xi)]
        k = np.isfinite(d)
        if k.mean() < 0.3:
            return None
        med = float(np.median(d[k]))
        rx0 = x0 - med - ms  # right window's first column, source pixels
        rw = self.w + 2 * self.m
        if rx0 < 0 or rx0 + rw / s + 1 > t.w:
            return None
        xs_r = rx0 + (np.arange(rw) + 0.5) / s - 0.5
        left = _bilinear(t.left, ys, xs)
        right = _bilinear(t.right, ys, xs_r)
        # Each left pixel's match, source column xs - d, in the zoomed right window's columns.
        xr = (xs[None, :] - d - rx0 + 0.5) * s - 0.5
        return left, right, xr, t.occlusion[np.ix_(yi, xi)]

    def batch(self, n):
        ls, rs, xs, os_ = zip(*[self.crop() for _ in range(n)])
        return np.stack(ls), np.stack(rs), np.stack(xs), np.stack(os_)


# ---------------------------------------------------------------------------------------------
# Networks
# ---------------------------------------------------------------------------------------------

def build_networks(torch, channels, feature_dim, mlp_hidden, head="full"):
    nn = torch.nn
    F = torch.nn.functional

    def conv_bn(cin, cout, k=3):
        return nn.Sequential(nn.Conv2d(cin, cout, k, padding=k // 2, bias=False), nn.BatchNorm2d(cout))

    class ResBlock(nn.Module):
        def __init__(self, cin, cout):
            super().__init__()
            self.a = conv_bn(cin, cout)
            self.b = conv_bn(cout, cout)
            self.shortcut = conv_bn(cin, cout, 1) if cin != cout else None

        def forward(self, x):
            y = self.b(F.relu(self.a(x)))
            return y + (self.shortcut(x) if self.shortcut is not None else x)

    class Fuser(nn.Module):
        """Gated attention fusion of a finer X and an upsampled coarser Y: w = sigmoid(L(X + Y))."""

        def __init__(self, c):
            super().__init__()
            self.local = nn.Sequential(conv_bn(c, c // 4, 1), nn.ReLU(), conv_bn(c // 4, c, 1))

        def forward(self, x, y):
            w = torch.sigmoid(self.local(x + y))
            return x * w + y * (1 - w)

    class Features(nn.Module):
        def __init__(self):
            super().__init__()
            c = channels
            self.stem = nn.Sequential(conv_bn(1, c // 2), nn.ReLU(), conv_bn(c // 2, c // 2), nn.ReLU())
            self.scales = nn.ModuleList([nn.Sequential(ResBlock(c // 2, c), ResBlock(c, c)) for _ in range(3)])
            self.fuse_4_2 = Fuser(c)
            self.fuse_2_1 = Fuser(c)
            if head == "light":
                # The last 3x3 convolution of feature_dim^2 weights was the costliest layer (37 k
                # of ~100 k multiply-adds per pixel at 64-d): a 1x1 one mixes the channels instead.
                self.head = nn.Sequential(conv_bn(c, feature_dim), nn.ReLU(),
                                          nn.Conv2d(feature_dim, feature_dim, 1, bias=False))
            else:
                self.head = nn.Sequential(conv_bn(c, feature_dim), nn.ReLU(),
                                          nn.Conv2d(feature_dim, feature_dim, 3, padding=1, bias=False))

        def forward(self, x):
            # scale_factor (not size=) keeps the ONNX graph free of Shape nodes (OpenCV 4.6).
            x2 = F.interpolate(x, scale_factor=0.5, mode="bilinear", align_corners=False)
            x4 = F.interpolate(x, scale_factor=0.25, mode="bilinear", align_corners=False)
            f1 = self.scales[0](self.stem(x))
            f2 = self.scales[1](self.stem(x2))
            f4 = self.scales[2](self.stem(x4))
            f2 = self.fuse_4_2(f2, F.interpolate(f4, scale_factor=2.0, mode="bilinear", align_corners=False))
            f1 = self.fuse_2_1(f1, F.interpolate(f2, scale_factor=2.0, mode="bilinear", align_corners=False))
            return self.head(f1)

    mlp = nn.Sequential(nn.Linear(2 * feature_dim, mlp_hidden), nn.ReLU(), nn.Linear(mlp_hidden, mlp_hidden),
                        nn.ReLU(), nn.Linear(mlp_hidden, 1))
    return Features(), mlp


# ---------------------------------------------------------------------------------------------
# Training
# ---------------------------------------------------------------------------------------------

def sample_row(torch, f, xr):
    """Features f (B, C, H, W) at fractional columns xr (B, H, W') of the same row, linear."""
    B, C, H, W = f.shape
    x0 = torch.floor(xr).clamp(0, W - 2)
    a = (xr - x0).clamp(0, 1).unsqueeze(1)
    i0 = x0.long().unsqueeze(1).expand(B, C, H, xr.shape[-1])
    return torch.gather(f, 3, i0) * (1 - a) + torch.gather(f, 3, i0 + 1) * a


def offsets(torch, shape, gen):
    """+/- U[1, 4] px, a fresh draw."""
    mag = 1 + 3 * torch.rand(shape, generator=gen)
    sign = torch.where(torch.rand(shape, generator=gen) < 0.5, -1.0, 1.0)
    return mag * sign


def far_negatives(torch, xr, width, bounds, gen):
    """A negative at xr +/- U[lo, hi] px on the side with room (the other side when one falls out)."""
    lo, hi = bounds
    mag = lo + (hi - lo) * torch.rand(xr.shape, generator=gen)
    sign = torch.where(torch.rand(xr.shape, generator=gen) < 0.5, -1.0, 1.0)
    n = xr + sign * mag
    out = (n < 0) | (n > width - 1)
    return torch.where(out, xr - sign * mag, n)


def edge_negatives(torch, xr, known, reach, gen):
    """For each left pixel, the match column its disparity would have if it were that of a random
    neighbour within +/- reach px (rows and columns): xr(y + oy, x + ox) - ox, with a mask of the
    pixels where the neighbour's truth is known and lies 1.5 px or more off the pixel's own."""
    B, H, W = xr.shape
    oy = torch.randint(-reach, reach + 1, (B, H, W), generator=gen)
    ox = torch.randint(-reach, reach + 1, (B, H, W), generator=gen)
    yy = (torch.arange(H)[None, :, None] + oy).clamp(0, H - 1)
    xx = (torch.arange(W)[None, None, :] + ox).clamp(0, W - 1)
    b = torch.arange(B)[:, None, None]
    n = xr[b, yy, xx] - (xx - torch.arange(W)[None, None, :]).float()
    ok = known[b, yy, xx] & known & ((n - xr).abs() >= 1.5)
    return n, ok


def targets(torch, xr, occ, width, gen, two_sided):
    """The match column xr of each left pixel (NaN = unknown) and negatives at xr +/- U[1, 4]
    (one, or one on each side), with the visible and hidden pixels whose samples all lie in the
    right window of `width` columns."""
    xr = torch.from_numpy(xr.astype(np.float32))
    occ = torch.from_numpy(occ.astype(np.int64))
    known = torch.isfinite(xr)
    xr = torch.where(known, xr, torch.zeros_like(xr))
    n1 = xr + offsets(torch, xr.shape, gen)
    inside = known & (xr >= 0) & (xr <= width - 1) & (n1 >= 0) & (n1 <= width - 1)
    n2 = None
    if two_sided:
        n2 = xr - torch.sign(n1 - xr) * (1 + 3 * torch.rand(xr.shape, generator=gen))  # the other side
        inside &= (n2 >= 0) & (n2 <= width - 1)
    return xr, n1, n2, inside & (occ == 0), inside & (occ == 1)


def to_input(torch, a):
    return torch.from_numpy((a.astype(np.float32) / 255.0 - MEAN) / STD).unsqueeze(1)


class Bar:
    def __init__(self, what, total, log):
        self.what, self.total, self.log, self.t0, self.last = what, total, log, time.time(), 0

    def update(self, done, text):
        now = time.time()
        if now - self.last < 1 and done < self.total:
            return
        self.last = now
        frac = min(1.0, done / self.total)
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        sys.stderr.write(f"\r{self.what} [{bar}] {100 * frac:5.1f} % {text} ({now - self.t0:5.0f} s)")
        sys.stderr.flush()
        if done >= self.total:
            sys.stderr.write("\n")


def train_features(torch, net, sampler, a, log):
    F = torch.nn.functional
    gen = torch.Generator().manual_seed(a.seed)
    opt = torch.optim.Adam(net.parameters(), lr=a.lr)
    steps_total = a.feature_steps
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=a.lr, total_steps=steps_total, pct_start=0.1)
    net.train()
    bar = Bar("features", steps_total, log)
    t0, losses = time.time(), []
    for step in range(steps_total):
        if time.time() - t0 > 60 * a.feature_minutes:
            log(f"features: time limit {a.feature_minutes} min reached at step {step}")
            break
        L, R, xr, occ = sampler.batch(a.batch)
        xr_known = torch.from_numpy(np.isfinite(xr))
        fl = F.normalize(net(to_input(torch, L)), dim=1)
        fr = F.normalize(net(to_input(torch, R)), dim=1)
        xr, n1, n2, vis, hid = targets(torch, xr, occ, fr.shape[-1], gen, True)
        s_pos = (fl * sample_row(torch, fr, xr)).sum(1)
        s_n1 = (fl * sample_row(torch, fr, n1)).sum(1)
        s_n2 = (fl * sample_row(torch, fr, n2)).sum(1)
        trip = F.relu(a.margin - s_pos + s_n1)[vis]
        loss = trip.mean()
        if a.far_negative is not None:
            # A negative farther off: near negatives teach the local texture, and in flat regions
            # they are out of reach; a far one teaches the context that still tells the match
            # apart there (the ambiguity SGM cannot resolve when every hypothesis looks alike).
            n3 = far_negatives(torch, xr, fr.shape[-1], a.far_negative, gen)
            s_n3 = (fl * sample_row(torch, fr, n3)).sum(1)
            ok = vis & (n3 >= 0) & (n3 <= fr.shape[-1] - 1)
            if ok.any():
                loss = loss + F.relu(a.margin - s_pos + s_n3)[ok].mean()
        if a.edge_negative:
            # Near a depth edge, a pixel's big receptive field sees the other surface too, and
            # its best match drifts to that surface's disparity (the fattened foreground, or the
            # background leaking in). The disparity of a neighbour up to `reach` px away is that
            # hard negative wherever it differs by 1.5 px or more.
            n4, ok4 = edge_negatives(torch, xr, xr_known, a.edge_negative, gen)
            ok4 &= vis & (n4 >= 0) & (n4 <= fr.shape[-1] - 1)
            if ok4.any():
                s_n4 = (fl * sample_row(torch, fr, n4.clamp(0, fr.shape[-1] - 1))).sum(1)
                loss = loss + F.relu(a.margin - s_pos + s_n4)[ok4].mean()
        if hid.any():
            # Hidden left pixels: their surface is not in the right image, so no right feature
            # nearby should look like them.
            occ_loss = 0.5 * (F.relu(s_n1[hid]) + F.relu(s_n2[hid])).mean()
            loss = loss + a.occlusion_weight * occ_loss
        else:
            occ_loss = torch.zeros(())
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        with torch.no_grad():
            acc = (s_pos[vis] > s_n1[vis]).float().mean().item()
        losses.append((loss.item(), acc))
        if (step + 1) % 25 == 0 or step + 1 == steps_total:
            m = np.mean(losses[-25:], axis=0)
            log(f"features step {step + 1} loss {m[0]:.4f} pos>neg {100 * m[1]:.1f} % "
                f"occ {occ_loss.item():.4f} lr {sched.get_last_lr()[0]:.2e} {time.time() - t0:.0f} s", quiet=True)
        bar.update(step + 1, f"loss {np.mean([l for l, _ in losses[-25:]]):.4f}")
    bar.update(steps_total, "")
    net.eval()
    return losses


def train_mlp(torch, net, mlp, sampler, a, log):
    F = torch.nn.functional
    gen = torch.Generator().manual_seed(a.seed + 1)
    opt = torch.optim.Adam(mlp.parameters(), lr=a.mlp_lr)
    bar = Bar("mlp", a.mlp_steps, log)
    t0, losses = time.time(), []
    for step in range(a.mlp_steps):
        if time.time() - t0 > 60 * a.mlp_minutes:
            log(f"mlp: time limit {a.mlp_minutes} min reached at step {step}")
            break
        L, R, xr, occ = sampler.batch(a.batch)
        with torch.no_grad():  # frozen features, raw as the matcher feeds them
            fl, fr = net(to_input(torch, L)), net(to_input(torch, R))
            xr, n1, _, vis, hid = targets(torch, xr, occ, fr.shape[-1], gen, False)
            C = fl.shape[1]
            ref = fl.permute(0, 2, 3, 1)
            pos = sample_row(torch, fr, xr).permute(0, 2, 3, 1)
            neg = sample_row(torch, fr, n1).permute(0, 2, 3, 1)
            x_pos = torch.cat([ref[vis], pos[vis]], 1)
            x_neg = torch.cat([ref[vis | hid], neg[vis | hid]], 1)
            x_hid = torch.cat([ref[hid], pos[hid]], 1)  # a hidden pixel matches nothing
            x = torch.cat([x_pos, x_neg, x_hid], 0).reshape(-1, 2 * C)
            y = torch.cat([torch.ones(len(x_pos)), torch.zeros(len(x_neg) + len(x_hid))])
            w = torch.cat([torch.full((len(x_pos),), 1.0), torch.full((len(x_neg) + len(x_hid),),
                                                                       len(x_pos) / max(1, len(x_neg) + len(x_hid)))])
        logit = mlp(x).reshape(-1)
        loss = F.binary_cross_entropy_with_logits(logit, y, weight=w)
        opt.zero_grad()
        loss.backward()
        opt.step()
        with torch.no_grad():
            acc = ((logit > 0).float() == y).float().mean().item()
        losses.append((loss.item(), acc))
        if (step + 1) % 25 == 0:
            m = np.mean(losses[-25:], axis=0)
            log(f"mlp step {step + 1} bce {m[0]:.4f} accuracy {100 * m[1]:.1f} % {time.time() - t0:.0f} s", quiet=True)
        bar.update(step + 1, f"bce {np.mean([l for l, _ in losses[-25:]]):.4f}")
    bar.update(a.mlp_steps, "")
    return losses


# ---------------------------------------------------------------------------------------------
# Export
# ---------------------------------------------------------------------------------------------

def export(torch, net, mlp, a, out, log, extra):
    os.makedirs(os.path.join(out, "reference"), exist_ok=True)
    fpath, mpath = os.path.join(out, "features.onnx"), os.path.join(out, "mlp.onnx")
    net.eval()
    mlp.eval()
    with torch.no_grad():
        torch.onnx.export(net, torch.zeros(1, 1, a.tile, a.tile), fpath, opset_version=11, input_names=["image"],
                          output_names=["features"], do_constant_folding=True)
        torch.onnx.export(mlp, torch.zeros(1, 2 * a.feature_dim), mpath, opset_version=11, input_names=["pair"],
                          output_names=["logit"], do_constant_folding=True)
    # The converter's fix for OpenCV 4.6 (Identity nodes on initializers, which the exporter makes
    # for weights used more than once, such as the shared stem).
    sys.path.insert(0, os.path.join(HERE, "..", "models"))
    from convert_torchscript import fix_identity_initializers
    fixed = fix_identity_initializers(fpath) + fix_identity_initializers(mpath)
    # Reference outputs for dimkit's C++ test (OpenCV DNN must reproduce them).
    rng = np.random.default_rng(1)
    yy, xx = np.mgrid[0:a.tile, 0:a.tile].astype(np.float64)
    img = (128 + 60 * np.sin(xx / 7.0) * np.cos(yy / 11.0) + 40 * np.sin((xx + 2 * yy) / 23.0)
           + rng.normal(0, 8, xx.shape)).clip(0, 255).astype(np.float32)
    with torch.no_grad():
        feat = net(to_input(torch, img[None]))[0].numpy()
        idx = rng.integers(0, a.tile, size=(32, 4))
        p = [np.concatenate([feat[:, i, j], feat[:, i, j]]) for i, j, _, _ in idx[:16]]
        p += [np.concatenate([feat[:, i, j], feat[:, k, l]]) for i, j, k, l in idx[16:]]
        p = np.stack(p).astype(np.float32)
        sims = torch.sigmoid(mlp(torch.from_numpy(p))).reshape(-1).numpy()
    # Features at 2048 pixels rather than the whole tile (64 x 512 x 512 floats would be 67 MB).
    pix = np.stack([rng.integers(0, a.tile, 2048), rng.integers(0, a.tile, 2048)], 1).astype(np.int32)
    samples = feat[:, pix[:, 0], pix[:, 1]]
    for name, arr in (("image", img), ("features", samples), ("pairs", p), ("similarities", sims)):
        np.ascontiguousarray(arr, dtype="<f4").tofile(os.path.join(out, "reference", name + ".f32"))
    np.ascontiguousarray(pix, dtype="<i4").tofile(os.path.join(out, "reference", "feature_pixels.i32"))
    torch.save({"features": net.state_dict(), "mlp": mlp.state_dict()}, os.path.join(out, "weights.pt"))
    model = {
        "name": a.name,
        "features": "features.onnx",
        "mlp": "mlp.onnx",
        "feature_dim": a.feature_dim,
        "tile": a.tile,
        "overlap": a.overlap,
        "pad_multiple": 8,
        "input": {"scale": 1 / 255.0, "mean": MEAN, "std": STD},
        "mlp_layers": [2 * a.feature_dim, a.mlp_hidden, a.mlp_hidden, 1],
        "reference": {"image": "reference/image.f32", "image_shape": [a.tile, a.tile],
                      "features": "reference/features.f32", "features_shape": [a.feature_dim, len(pix)],
                      "feature_pixels": "reference/feature_pixels.i32",
                      "pairs": "reference/pairs.f32", "pairs_shape": [len(p), 2 * a.feature_dim],
                      "similarities": "reference/similarities.f32"},
        "training": extra,
        "checks": {"identity_initializers_replaced": fixed},
    }
    tmp = os.path.join(out, "model.json.tmp")
    with open(tmp, "w") as f:
        json.dump(model, f, indent=2)
    os.replace(tmp, os.path.join(out, "model.json"))
    log(f"exported {fpath} ({os.path.getsize(fpath) / 1e6:.2f} MB), {mpath} ({os.path.getsize(mpath) / 1e6:.2f} MB)")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Example:\n  tools/train/make_dataset.sh out/train_data\n"
                                       "  /usr/bin/python3 tools/train/train.py out/train_data/pairs/* --out models/mine\n"
                                       "  dimkit match scene.json --ref v02 --similarity cosine --model models/mine/model.json "
                                       "--prior epipolar --out v02.tif")
    p.add_argument("pairs", nargs="+", help="folders written by dimkit export-pairs (each with index.csv)")
    p.add_argument("--out", required=True, help="model folder to write")
    p.add_argument("--feature-steps", type=int, default=1500, help="feature-network batches")
    p.add_argument("--feature-minutes", type=float, default=40, help="stop feature training after this")
    p.add_argument("--mlp-steps", type=int, default=600)
    p.add_argument("--mlp-minutes", type=float, default=10)
    p.add_argument("--batch", type=int, default=4, help="crops per batch")
    p.add_argument("--crop", default="64x128", help="left crop, HxW (the right window is 64 px wider)")
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--mlp-lr", type=float, default=1e-3)
    p.add_argument("--margin", type=float, default=0.3, help="triplet margin on the cosine")
    p.add_argument("--occlusion-weight", type=float, default=0.5)
    p.add_argument("--channels", type=int, default=32, help="width of the scale branches")
    p.add_argument("--feature-dim", type=int, default=64)
    p.add_argument("--mlp-hidden", type=int, default=128)
    p.add_argument("--tile", type=int, default=512, help="ONNX input size (inference tile)")
    p.add_argument("--overlap", type=int, default=64, help="pixels discarded at inner tile sides")
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--head", choices=["full", "light"], default="full",
                   help="feature head: two 3x3 convolutions (full), or 3x3 then 1x1 (light, ~1/3 fewer operations)")
    p.add_argument("--augment", action="store_true",
                   help="radiometric augmentation, drawn per view: gain, offset, gamma, 12-bit path, noise, blur, JPEG")
    p.add_argument("--scale-augment", metavar="LO,HI",
                   help="zoom half the crops (both views alike) by a factor drawn log-uniformly in [LO, HI], "
                        "e.g. 0.6,1.6; disparities scale with it")
    p.add_argument("--far-negative", metavar="LO,HI",
                   help="a third triplet term with a negative at +/- U[LO, HI] px (say 5,28; the right "
                        "window reaches 32 px past the crop's median disparity)")
    p.add_argument("--edge-negative", type=int, metavar="REACH", default=0,
                   help="a triplet term with a negative at the disparity of a neighbour up to REACH px "
                        "away, where it differs by >= 1.5 px (depth edges; 0 = off)")
    p.add_argument("--balance-folders", action="store_true",
                   help="every PAIRS_DIR weighs alike in sampling (else by known pixels)")
    p.add_argument("--name", default="dimkit-small: compact MS-AFF-like features trained on dimkit's synthetic pairs",
                   help="the model's name in model.json")
    a = p.parse_args(argv)
    try:
        crop_h, crop_w = (int(v) for v in a.crop.lower().split("x"))
    except ValueError:
        p.error(f"--crop: expected HxW such as 64x128, got '{a.crop}'")
    if crop_h % 8 or crop_w % 8:
        p.error(f"--crop: both sides must be multiples of 8, got {a.crop}")
    if a.tile % 8 or a.tile <= 2 * a.overlap:
        p.error(f"--tile {a.tile} must be a multiple of 8 and larger than twice --overlap {a.overlap}")
    try:
        tiles, known = load_dataset(a.pairs, crop_h, crop_w)
    except DatasetError as e:
        print(f"train.py: {e}", file=sys.stderr)
        return 2
    import torch
    torch.manual_seed(a.seed)
    torch.set_num_threads(a.threads)
    os.makedirs(a.out, exist_ok=True)
    logf = open(os.path.join(a.out, "train.log"), "w")

    def log(msg, quiet=False):
        logf.write(msg + "\n")
        logf.flush()
        if not quiet:
            sys.stderr.write(msg + "\n")

    log(f"train.py: {len(tiles)} tiles from {len(a.pairs)} exports, {known} known disparities; torch "
        f"{torch.__version__}, {a.threads} threads")
    net, mlp = build_networks(torch, a.channels, a.feature_dim, a.mlp_hidden, a.head)
    params = sum(q.numel() for q in net.parameters()), sum(q.numel() for q in mlp.parameters())
    log(f"features: {params[0]} parameters; mlp: {params[1]}")
    scale = None
    if a.scale_augment:
        try:
            scale = tuple(float(v) for v in a.scale_augment.split(","))
        except ValueError:
            scale = ()
        if len(scale) != 2 or not 0 < scale[0] <= scale[1]:
            p.error(f"--scale-augment: expected LO,HI with 0 < LO <= HI, got {a.scale_augment!r}")
    if a.far_negative:
        try:
            far = tuple(float(v) for v in a.far_negative.split(","))
        except ValueError:
            far = ()
        if len(far) != 2 or not 1 <= far[0] <= far[1]:
            p.error(f"--far-negative: expected LO,HI with 1 <= LO <= HI, got {a.far_negative!r}")
        a.far_negative = far
    sampler = Sampler(tiles, crop_h, crop_w, 32, np.random.default_rng(a.seed), a.augment, a.balance_folders,
                      scale)
    t0 = time.time()
    fl = train_features(torch, net, sampler, a, log)
    t1 = time.time()
    ml = train_mlp(torch, net, mlp, sampler, a, log)
    t2 = time.time()
    extra = {"exports": [os.path.abspath(d) for d in a.pairs], "tiles": len(tiles), "known_disparities": known,
             "feature_steps": len(fl), "feature_seconds": round(t1 - t0, 1),
             "final_triplet_loss": float(np.mean([l for l, _ in fl[-50:]])),
             "final_pos_gt_neg": float(np.mean([c for _, c in fl[-50:]])),
             "mlp_steps": len(ml), "mlp_seconds": round(t2 - t1, 1),
             "final_bce": float(np.mean([l for l, _ in ml[-50:]])) if ml else None,
             "parameters": {"features": params[0], "mlp": params[1]}}
    export(torch, net, mlp, a, a.out, log, extra)
    with open(os.path.join(a.out, "config.json"), "w") as f:
        json.dump(vars(a), f, indent=2)
    log(f"train.py: done in {t2 - t0:.0f} s -> {a.out}/model.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
