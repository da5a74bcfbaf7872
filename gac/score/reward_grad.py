"""Per-sample reward gradients grad_theta r_theta(x, a) for a batch: the `grad r` term of Eq. 4.

Flat parameter order (used by every `[B, P]` tensor in gac.score): the order of
`torch.nn.utils.parameters_to_vector(reward_net.parameters())`, i.e. `named_parameters()` in
registration order, each tensor flattened row-major. For an `nn.Sequential` MLP that is
`W_0, b_0, W_1, b_1, ...` with `W_k` of shape `[out, in]`. `P = sum(p.numel())`.

Two implementations:
- `method="func"`: torch.func.vmap(grad(...)) over `functional_call`; works for any nn.Module
  taking `(obs, action)` with a leading batch dimension and returning one reward per sample.
- `method="closed_form"`: hand-written backpropagation through a `SequentialReward` (Linear layers
  and elementwise activations), batched over samples; checked against `"func"` in the tests.
`method="auto"` picks the closed form when the module supports it.
"""

from __future__ import annotations

from typing import Literal, Protocol, runtime_checkable

import torch
from torch import Tensor, nn
from torch.func import functional_call, grad, vmap

GradMethod = Literal["auto", "func", "closed_form"]


@runtime_checkable
class SequentialReward(Protocol):
    """A reward `r(x, a) = net(inputs(x, a))` with `net` an nn.Sequential of Linear/activations."""

    net: nn.Sequential

    def inputs(self, obs: Tensor, action: Tensor) -> Tensor: ...


def num_params(module: nn.Module) -> int:
    """dim theta: the length of the flat parameter vector P."""
    return sum(p.numel() for p in module.parameters())


def per_sample_reward_grad(
    reward_net: nn.Module, obs: Tensor, action: Tensor, method: GradMethod = "auto"
) -> Tensor:
    """grad_theta r_theta(x_b, a_b) for each sample b (Eq. 4's regression target term).

    Args:
        reward_net: module with `forward(obs [B, obs_dim], action [B, action_dim])` returning
            `[B]` or `[B, 1]` rewards.
        obs: `[B, obs_dim]`; action: `[B, action_dim]` (one-hot for discrete actions).
        method: "func" (torch.func, any module), "closed_form" (SequentialReward only) or "auto".
    Returns:
        `[B, P]`, detached, in the flat parameter order documented in this module.
    """
    if obs.ndim != 2 or action.ndim != 2 or obs.shape[0] != action.shape[0]:
        raise ValueError(
            f"obs and action must be [B, dim] with the same B; got {tuple(obs.shape)} and "
            f"{tuple(action.shape)}"
        )
    if method not in ("auto", "func", "closed_form"):
        raise ValueError(f"unknown method {method!r}; expected auto, func or closed_form")
    supported = isinstance(reward_net, SequentialReward) and _closed_form_ok(reward_net)
    use_closed = method == "closed_form" or (method == "auto" and supported)
    if use_closed:
        if not isinstance(reward_net, SequentialReward):
            raise ValueError(
                f"closed_form needs a SequentialReward (with .net and .inputs); got "
                f"{type(reward_net).__name__}"
            )
        return sequential_per_sample_grad(reward_net.net, reward_net.inputs(obs, action))
    return func_per_sample_grad(reward_net, obs, action)


def func_per_sample_grad(reward_net: nn.Module, obs: Tensor, action: Tensor) -> Tensor:
    """torch.func path: vmap over samples of grad of `functional_call(reward_net, theta, (x, a))`.

    Returns `[B, P]` in parameters_to_vector order. Buffers are held fixed.
    """
    params = {k: v.detach() for k, v in reward_net.named_parameters()}
    buffers = {k: v.detach() for k, v in reward_net.named_buffers()}

    def reward_one(p: dict[str, Tensor], x: Tensor, a: Tensor) -> Tensor:
        out = functional_call(reward_net, (p, buffers), (x.unsqueeze(0), a.unsqueeze(0)))
        if out.numel() != 1:
            raise ValueError(f"reward_net must return one reward per sample; got {out.shape}")
        return out.sum()

    grads = vmap(grad(reward_one), in_dims=(None, 0, 0))(params, obs, action)
    batch = obs.shape[0]
    return torch.cat([grads[k].reshape(batch, -1) for k in params], dim=1)


_ACTIVATIONS = (nn.ReLU, nn.Tanh, nn.Sigmoid, nn.Identity, nn.ELU, nn.LeakyReLU)


def _closed_form_ok(reward_net: SequentialReward) -> bool:
    layers = list(reward_net.net)
    return all(isinstance(m, (nn.Linear, *_ACTIVATIONS)) for m in layers) and any(
        isinstance(m, nn.Linear) for m in layers
    )


def _activation_slope(layer: nn.Module, pre: Tensor, out: Tensor) -> Tensor:
    """d out / d pre for an elementwise activation, from its input `pre` and output `out`."""
    if isinstance(layer, nn.ReLU):
        return (pre > 0).to(pre.dtype)
    if isinstance(layer, nn.Tanh):
        return 1.0 - out * out
    if isinstance(layer, nn.Sigmoid):
        return out * (1.0 - out)
    if isinstance(layer, nn.Identity):
        return torch.ones_like(pre)
    if isinstance(layer, nn.ELU):
        return torch.where(pre > 0, torch.ones_like(pre), out + layer.alpha)
    if isinstance(layer, nn.LeakyReLU):
        slope = torch.full_like(pre, layer.negative_slope)
        return torch.where(pre > 0, torch.ones_like(pre), slope)
    raise ValueError(f"closed_form does not support layer {type(layer).__name__}")


@torch.no_grad()
def sequential_per_sample_grad(net: nn.Sequential, inputs: Tensor) -> Tensor:
    """Closed-form per-sample gradient of a scalar-output MLP `net(inputs)` w.r.t. its parameters.

    Backpropagation by hand, batched: for a Linear layer with input `z [B, in]` and output
    sensitivity `delta [B, out]`, dW = delta z^T (`[B, out, in]`), db = delta, and the
    sensitivity passed down is `delta W`; an activation multiplies `delta` by its slope.
    Args:
        net: nn.Sequential of nn.Linear and elementwise activations, final width 1.
        inputs: `[B, in_dim]`.
    Returns:
        `[B, P]` in parameters_to_vector order (W_0, b_0, W_1, b_1, ...).
    """
    layers = list(net)
    saved: list[tuple[Tensor, Tensor]] = []  # (input, output) of each layer
    h = inputs
    for layer in layers:
        if not isinstance(layer, (nn.Linear, *_ACTIVATIONS)):
            raise ValueError(f"closed_form does not support layer {type(layer).__name__}")
        out = layer(h)
        saved.append((h, out))
        h = out
    if h.shape[-1] != 1:
        raise ValueError(f"closed_form needs a scalar-output network; final width is {h.shape[-1]}")
    batch = inputs.shape[0]
    delta = torch.ones(batch, 1, dtype=inputs.dtype, device=inputs.device)
    pieces: list[Tensor] = []  # collected from the last layer to the first
    for layer, (z, out) in zip(reversed(layers), reversed(saved), strict=True):
        if isinstance(layer, nn.Linear):
            if layer.bias is not None:
                pieces.append(delta)
            pieces.append((delta.unsqueeze(2) * z.unsqueeze(1)).reshape(batch, -1))
            delta = delta @ layer.weight
        else:
            delta = delta * _activation_slope(layer, z, out)
    return torch.cat(pieces[::-1], dim=1)


def write_flat_grad(module: nn.Module, flat: Tensor) -> None:
    """Set each `p.grad` of `module` from a flat `[P]` vector in parameters_to_vector order.

    For Algorithm 3's reward step with a torch optimizer: ascending along
    g_E(x0, a0) - g_L(x0, a0~pi) is `write_flat_grad(reward_net, -(g_E - g_L).mean(0))`
    followed by `reward_opt.step()`.
    """
    params = list(module.parameters())
    total = sum(p.numel() for p in params)
    if flat.shape != (total,):
        raise ValueError(f"flat gradient must have shape ({total},); got {tuple(flat.shape)}")
    offset = 0
    for p in params:
        n = p.numel()
        p.grad = flat[offset : offset + n].view_as(p).to(dtype=p.dtype, device=p.device).clone()
        offset += n
