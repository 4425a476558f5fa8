#!/usr/bin/python3
"""The peer of bench/bench_nn_network.cpp: the same network (docs/model.md) in PyTorch, on the CPU with
OpenBLAS and 2 threads, at the same sizes. Prints one line per measurement:
    peer_torch train_step batch=64 seconds=... frames_per_s=... cpu_seconds=...
    peer_torch inference batch=B seconds=... frames_per_s=... cpu_seconds=...
(cpu_seconds: process CPU time of all threads, as the CPU column of ratbody_bench's network rows.)
Run with Debian's python3 and python3-torch (make bench installs it):  /usr/bin/python3 bench/peer_torch.py
"""
import math
import sys
import time

import torch
import torch.nn.functional as F

D, HEADS, HIDDEN, ENC, DEC, K, N, FEAT = 128, 8, 512, 3, 3, 10, 157, 3 + 64


class Attention(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.q, self.k, self.v, self.o = (torch.nn.Linear(D, D) for _ in range(4))

    def forward(self, xq, xkv, keep):
        b, lq, _ = xq.shape
        lk = xkv.shape[1]
        dh = D // HEADS
        q = self.q(xq).view(b, lq, HEADS, dh).transpose(1, 2)
        k = self.k(xkv).view(b, lk, HEADS, dh).transpose(1, 2)
        v = self.v(xkv).view(b, lk, HEADS, dh).transpose(1, 2)
        s = q @ k.transpose(-1, -2) / math.sqrt(dh)
        if keep is not None:
            s = s.masked_fill(~keep[:, None, None, :], float("-inf"))
        p = torch.softmax(s, dim=-1)
        return self.o((p @ v).transpose(1, 2).reshape(b, lq, D))


class FFN(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.fc1, self.fc2 = torch.nn.Linear(D, HIDDEN), torch.nn.Linear(HIDDEN, D)

    def forward(self, x):
        return self.fc2(F.gelu(self.fc1(x), approximate="tanh"))


class Encoder(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.ln1, self.ln2, self.attn, self.ffn = torch.nn.LayerNorm(D), torch.nn.LayerNorm(D), Attention(), FFN()

    def forward(self, x, keep):
        n1 = self.ln1(x)
        h = x + self.attn(n1, n1, keep)
        return h + self.ffn(self.ln2(h))


class Decoder(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.ln1, self.ln2, self.ln3 = (torch.nn.LayerNorm(D) for _ in range(3))
        self.self_attn, self.cross_attn, self.ffn = Attention(), Attention(), FFN()

    def forward(self, q, m, keep):
        n1 = self.ln1(q)
        h1 = q + self.self_attn(n1, n1, None)
        h2 = h1 + self.cross_attn(self.ln2(h1), m, keep)
        return h2 + self.ffn(self.ln3(h2))


class Network(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.embed_p, self.embed_b, self.head = torch.nn.Linear(FEAT, D), torch.nn.Linear(FEAT, D), torch.nn.Linear(D, 3)
        self.encoder = torch.nn.ModuleList(Encoder() for _ in range(ENC))
        self.decoder = torch.nn.ModuleList(Decoder() for _ in range(DEC))
        self.ln_e, self.ln_d = torch.nn.LayerNorm(D), torch.nn.LayerNorm(D)

    def forward(self, fp, fb, keep=None):
        x = self.embed_p(fp)
        for layer in self.encoder:
            x = layer(x, keep)
        m = self.ln_e(x)
        q = self.embed_b(fb)
        for layer in self.decoder:
            q = layer(q, m, keep)
        return self.head(self.ln_d(q))


def main():
    torch.set_num_threads(2)
    torch.manual_seed(1)
    net = Network()
    opt = torch.optim.AdamW(net.parameters(), lr=1e-4, weight_decay=0.0)
    b = 64
    fp, fb, target = torch.randn(b, K, FEAT), torch.randn(b, N, FEAT), torch.randn(b, N, 3)
    for it in range(3):  # the first step warms up
        t0, c0 = time.perf_counter(), time.process_time()
        opt.zero_grad()
        loss = (net(fp, fb) - target).norm(dim=-1).mean()
        loss.backward()
        opt.step()
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
    print(f"peer_torch train_step batch={b} seconds={dt:.4f} frames_per_s={b / dt:.2f} cpu_seconds={dc:.4f}")
    with torch.no_grad():
        for b in (1, 64, 1024):
            fp, fb = torch.randn(b, K, FEAT), torch.randn(b, N, FEAT)
            net(fp[:1], fb[:1])
            t0, c0 = time.perf_counter(), time.process_time()
            for s in range(0, b, 64):
                net(fp[s:s + 64], fb[s:s + 64])
            dt, dc = time.perf_counter() - t0, time.process_time() - c0
            print(f"peer_torch inference batch={b} seconds={dt:.4f} frames_per_s={b / dt:.2f} cpu_seconds={dc:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
