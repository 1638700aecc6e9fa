"""Lean transformer layers: the math of torch's TransformerEncoderLayer / TransformerDecoderLayer
(multi-head attention, feed-forward, residuals, layer norms, pre- or post-norm), written with
``scaled_dot_product_attention`` and one fused q/k/v projection: a batch-1 update is cheaper than with the torch
modules, whose training path runs many small Python-level ops (measured in vae/README.md).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


class Attention(nn.Module):
    """Multi-head attention of queries x over keys/values ``memory`` (x itself when None)."""

    def __init__(self, d_model: int, heads: int, dropout: float) -> None:
        super().__init__()
        self.heads, self.dropout = heads, dropout
        self.qkv = nn.Linear(d_model, 3 * d_model)
        self.out = nn.Linear(d_model, d_model)
        nn.init.xavier_uniform_(self.qkv.weight)  # as torch's MultiheadAttention
        nn.init.zeros_(self.qkv.bias)
        nn.init.zeros_(self.out.bias)

    def forward(self, x: torch.Tensor, memory: torch.Tensor | None = None,
                valid: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, T, d), memory (B, S, d) or None, valid (B, S) True = key may be attended."""
        b, t, d = x.shape
        h = self.heads
        if memory is None:
            q, k, v = self.qkv(x).view(b, t, 3, h, d // h).permute(2, 0, 3, 1, 4)
        else:
            w, bias = self.qkv.weight, self.qkv.bias
            if memory.shape[1] == 1 and valid is None and not (self.training and self.dropout > 0):
                # softmax over one key is exactly 1: every query gets the value (q and k have zero gradient)
                return self.out(F.linear(memory, w[2 * d:], bias[2 * d:])).expand(b, t, d)
            q = F.linear(x, w[:d], bias[:d]).view(b, t, h, d // h).transpose(1, 2)
            s = memory.shape[1]
            k, v = F.linear(memory, w[d:], bias[d:]).view(b, s, 2, h, d // h).permute(2, 0, 3, 1, 4)
        mask = None if valid is None else valid[:, None, None, :]
        a = F.scaled_dot_product_attention(q, k, v, attn_mask=mask, dropout_p=self.dropout if self.training else 0.0)
        return self.out(a.transpose(1, 2).reshape(b, t, d))


class FeedForward(nn.Module):
    """Linear -> activation -> dropout -> linear."""

    def __init__(self, d_model: int, ff_size: int, dropout: float, activation: str) -> None:
        super().__init__()
        self.fc1, self.fc2 = nn.Linear(d_model, ff_size), nn.Linear(ff_size, d_model)
        self.act = F.gelu if activation == "gelu" else F.relu
        self.dropout = dropout

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(F.dropout(self.act(self.fc1(x)), self.dropout, self.training))


class Block(nn.Module):
    """One encoder layer (self-attention, feed-forward) or, with ``cross``, one decoder layer (+ cross-attention).

    Without ``self_attention`` the frames do not attend to each other: each output frame is a function of its own
    position and the memory only, so shifting the positions shifts the output (the decoder's inferred phase).
    """

    def __init__(self, d_model: int, heads: int, ff_size: int, dropout: float, activation: str,
                 norm_first: bool, cross: bool, self_attention: bool = True) -> None:
        super().__init__()
        self.norm_first, self.dropout = norm_first, dropout
        self.self_attn = Attention(d_model, heads, dropout) if self_attention else None
        self.cross_attn = Attention(d_model, heads, dropout) if cross else None
        self.ff = FeedForward(d_model, ff_size, dropout, activation)
        self.norms = nn.ModuleList(nn.LayerNorm(d_model) for _ in range(1 + self_attention + cross))

    def _residual(self, x: torch.Tensor, i: int, f) -> torch.Tensor:
        if self.norm_first:
            return x + F.dropout(f(self.norms[i](x)), self.dropout, self.training)
        return self.norms[i](x + F.dropout(f(x), self.dropout, self.training))

    def forward(self, x: torch.Tensor, valid: torch.Tensor, memory: torch.Tensor | None = None) -> torch.Tensor:
        """x (B, T, d) with valid (B, T) frames; decoder blocks also attend to memory (B, S, d)."""
        i = 0
        if self.self_attn is not None:
            x = self._residual(x, i, lambda h: self.self_attn(h, valid=valid))
            i += 1
        if self.cross_attn is not None:
            x = self._residual(x, i, lambda h: self.cross_attn(h, memory))
        return self._residual(x, len(self.norms) - 1, self.ff)


class Stack(nn.Module):
    """``layers`` blocks applied in order (TransformerEncoder / TransformerDecoder without a final norm)."""

    def __init__(self, layers: int, **block: object) -> None:
        super().__init__()
        self.layers = nn.ModuleList(Block(**block) for _ in range(layers))  # type: ignore[arg-type]

    def forward(self, x: torch.Tensor, valid: torch.Tensor, memory: torch.Tensor | None = None) -> torch.Tensor:
        for layer in self.layers:
            x = layer(x, valid, memory)
        return x
