"""Each activation and aggregation of neat-python 2.0, in C and in the twin's Python.

The two columns are the same float32 operations in the same order, with neat-python's own
scalings and clamps: sigmoid(5z), tanh(2.5z), sin(5z), gauss exp(-5 clamp(z, 3.4)^2),
softplus 0.2 log(1 + exp(5z)), inv 0 at 0, log of max(1e-7, z), empty product 1, other
empty aggregations 0, median2 (mean of the middle pair; mean of all for two or fewer).
``MATH`` says which float32 math functions each one needs.
"""

from __future__ import annotations


def _clamp_c(var: str, lo: str, hi: str) -> list[str]:
    return [f"if ({var} < {lo}) {{", f"    {var} = {lo};", f"}} else if ({var} > {hi}) {{", f"    {var} = {hi};", "}"]


ACT_C = {
    "identity": ["return z;"],
    "sigmoid": ["z = 5.0f * z;", *_clamp_c("z", "-60.0f", "60.0f"), "return 1.0f / (1.0f + snake_expf(-z));"],
    "tanh": ["z = 2.5f * z;", *_clamp_c("z", "-60.0f", "60.0f"), "return snake_tanhf(z);"],
    "sin": ["z = 5.0f * z;", *_clamp_c("z", "-60.0f", "60.0f"), "return snake_sinf(z);"],
    "gauss": [*_clamp_c("z", "-3.4f", "3.4f"), "return snake_expf(-5.0f * (z * z));"],
    "relu": ["return z > 0.0f ? z : 0.0f;"],
    "elu": ["return z > 0.0f ? z : snake_expf(z) - 1.0f;"],
    "lelu": ["return z > 0.0f ? z : 0.005f * z;"],
    "selu": ["return z > 0.0f ? 1.05070102f * z : 1.75809932f * (snake_expf(z) - 1.0f);"],
    "softplus": ["z = 5.0f * z;", *_clamp_c("z", "-60.0f", "60.0f"), "return 0.2f * snake_logf(1.0f + snake_expf(z));"],
    "clamped": [*_clamp_c("z", "-1.0f", "1.0f"), "return z;"],
    "inv": ["return z == 0.0f ? 0.0f : 1.0f / z;"],
    "log": ["return snake_logf(z > 1e-07f ? z : 1e-07f);"],
    "exp": [*_clamp_c("z", "-60.0f", "60.0f"), "return snake_expf(z);"],
    "abs": ["return z < 0.0f ? -z : z;"],
    "hat": ["z = 1.0f - (z < 0.0f ? -z : z);", "return z > 0.0f ? z : 0.0f;"],
    "square": ["return z * z;"],
    "cube": ["return (z * z) * z;"],
}


def _clamp_py(var: str, lo: str, hi: str) -> list[str]:
    return [f"if {var} < {lo}:", f"    {var} = {lo}", f"elif {var} > {hi}:", f"    {var} = {hi}"]


ACT_PY = {
    "identity": ["return z"],
    "sigmoid": ["z = _f(5.0 * z)", *_clamp_py("z", "-60.0", "60.0"), "return _f(1.0 / _f(1.0 + expf(-z)))"],
    "tanh": ["z = _f(2.5 * z)", *_clamp_py("z", "-60.0", "60.0"), "return tanhf(z)"],
    "sin": ["z = _f(5.0 * z)", *_clamp_py("z", "-60.0", "60.0"), "return sinf(z)"],
    "gauss": [*_clamp_py("z", "-_F_3_4", "_F_3_4"), "return expf(_f(-5.0 * _f(z * z)))"],
    "relu": ["return z if z > 0.0 else 0.0"],
    "elu": ["return z if z > 0.0 else _f(expf(z) - 1.0)"],
    "lelu": ["return z if z > 0.0 else _f(_F_0_005 * z)"],
    "selu": ["return _f(_F_SELU_L * z) if z > 0.0 else _f(_F_SELU_LA * _f(expf(z) - 1.0))"],
    "softplus": ["z = _f(5.0 * z)", *_clamp_py("z", "-60.0", "60.0"), "return _f(_F_0_2 * logf(_f(1.0 + expf(z))))"],
    "clamped": [*_clamp_py("z", "-1.0", "1.0"), "return z"],
    "inv": ["return 0.0 if z == 0.0 else _f(1.0 / z)"],
    "log": ["return logf(z if z > _F_1E_7 else _F_1E_7)"],
    "exp": [*_clamp_py("z", "-60.0", "60.0"), "return expf(z)"],
    "abs": ["return -z if z < 0.0 else z"],
    "hat": ["z = _f(1.0 - (-z if z < 0.0 else z))", "return z if z > 0.0 else 0.0"],
    "square": ["return _f(z * z)"],
    "cube": ["return _f(_f(z * z) * z)"],
}

MATH = {
    "sigmoid": {"exp"}, "tanh": {"tanh", "exp"}, "sin": {"sin"}, "gauss": {"exp"}, "elu": {"exp"}, "selu": {"exp"},
    "softplus": {"exp", "log"}, "log": {"log"}, "exp": {"exp"},
}

_LOOP = "for (k = node->first; k < end; k++) {"
AGG_WEIGHTED_SUM = ("sum", "mean")  # through snake_weighted_sum, the unrolled loop; the others loop over k themselves
AGG_C = {
    "sum": ["return snake_weighted_sum(node);"],
    "product": ["s = 1.0f;", _LOOP, "    s = s * (*snake_source[k] * snake_weight[k]);", "}", "return s;"],
    "max": ["if (node->count == 0u) {", "    return 0.0f;", "}", "s = *snake_source[node->first] * snake_weight[node->first];",
            _LOOP, "    x = *snake_source[k] * snake_weight[k];", "    if (x > s) {", "        s = x;", "    }", "}", "return s;"],
    "min": ["if (node->count == 0u) {", "    return 0.0f;", "}", "s = *snake_source[node->first] * snake_weight[node->first];",
            _LOOP, "    x = *snake_source[k] * snake_weight[k];", "    if (x < s) {", "        s = x;", "    }", "}", "return s;"],
    "maxabs": ["if (node->count == 0u) {", "    return 0.0f;", "}", "s = *snake_source[node->first] * snake_weight[node->first];",
               _LOOP, "    x = *snake_source[k] * snake_weight[k];", "    if ((x < 0.0f ? -x : x) > (s < 0.0f ? -s : s)) {",
               "        s = x;", "    }", "}", "return s;"],
    "mean": ["if (node->count == 0u) {", "    return 0.0f;", "}", "return snake_weighted_sum(node) / (float)node->count;"],
    "median": ["if (node->count == 0u) {", "    return 0.0f;", "}", "s = 0.0f;",
               "for (i = 0u; i < node->count; i++) {", "    k = (uint16_t)(node->first + i);",
               "    x = *snake_source[k] * snake_weight[k];", "    s = s + x;",
               "    for (j = i; j > 0u && buf[j - 1u] > x; j--) {", "        buf[j] = buf[j - 1u];", "    }", "    buf[j] = x;", "}",
               "if (node->count <= 2u) {", "    return s / (float)node->count;", "}",
               "if ((node->count & 1u) == 1u) {", "    return buf[node->count / 2u];", "}",
               "return (buf[node->count / 2u - 1u] + buf[node->count / 2u]) / 2.0f;"],
}

AGG_PY = {
    "sum": ["s = 0.0", "for x in xs:", "    s = _f(s + x)", "return s"],
    "product": ["s = 1.0", "for x in xs:", "    s = _f(s * x)", "return s"],
    "max": ["if not xs:", "    return 0.0", "s = xs[0]", "for x in xs[1:]:", "    if x > s:", "        s = x", "return s"],
    "min": ["if not xs:", "    return 0.0", "s = xs[0]", "for x in xs[1:]:", "    if x < s:", "        s = x", "return s"],
    "maxabs": ["if not xs:", "    return 0.0", "s = xs[0]", "for x in xs[1:]:", "    if abs(x) > abs(s):", "        s = x", "return s"],
    "mean": ["if not xs:", "    return 0.0", "s = 0.0", "for x in xs:", "    s = _f(s + x)", "return _f(s / len(xs))"],
    "median": ["if not xs:", "    return 0.0", "s = 0.0", "for x in xs:", "    s = _f(s + x)", "if len(xs) <= 2:",
               "    return _f(s / len(xs))", "b = sorted(xs)", "n = len(b)", "if n % 2 == 1:", "    return b[n // 2]",
               "return _f(_f(b[n // 2 - 1] + b[n // 2]) / 2.0)"],
}
