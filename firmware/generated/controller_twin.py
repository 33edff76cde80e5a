"""controller_twin.py: the float32 twin of controller.c, exported by snake-export 0.1.0.

genome sha256 82075f594cd555c05282016897a2eea430632cef2ca2fb1dacaef2d2b67fe558 (key 64, 3 nodes, 36 connections)
NEAT config sha256 33eaa873582e29f8c91f135cd4c46736b16b007cb51f5ae85c9194040b3a0e3c
task config sha256 b65e5c7c99604a9148135de22b5aa3d2481fee8b1cb781e580d58dff0728cd25
tool snake-export 0.1.0
command snake-export ../models/nav/best.pkl --fold-when-affine -o generated/controller.c

Pure Python, standard library only. Every operation of the C is here in the same order,
its result rounded to float32 (``_f``), so the two compute the same bits. Do not edit.
"""

import struct

_PACK = struct.Struct("<f")
_U32 = struct.Struct("<I")
_F32_OVERFLOW = 3.4028235677973366e38  # FLT_MAX plus half an ulp: rounds to infinity


def _f(x):
    """Round a Python float to the nearest float32 (ties to even), as IEEE 754 does."""
    try:
        return _PACK.unpack(_PACK.pack(x))[0]
    except OverflowError:
        if abs(x) < _F32_OVERFLOW:
            return 3.4028234663852886e38 if x > 0 else -3.4028234663852886e38
        return float("inf") if x > 0 else float("-inf")


def _bits(x):
    return _U32.unpack(_PACK.pack(x))[0]


def _from_bits(u):
    return _PACK.unpack(_U32.pack(u & 0xFFFFFFFF))[0]


def _trunc(x):
    """(int32_t)x of the C: toward zero."""
    return int(x)


def _pow2(k):
    return _from_bits((k + 127) << 23)


def expf(x):
    if x != x:
        return x
    if x > 88.0:
        x = 88.0
    if x < -87.0:
        return 0.0
    t = _f(x * _F_LOG2E)
    k = _trunc(_f(t + (0.5 if t >= 0.0 else -0.5)))
    kf = float(k)
    r = _f(x - _f(kf * _F_LN2_HI))
    r = _f(r - _f(kf * _F_LN2_LO))
    p = _F_E7
    for c in (_F_E6, _F_E5, _F_E4, _F_E3, 0.5, 1.0, 1.0):
        p = _f(_f(p * r) + c)
    return _f(p * _pow2(k))


def tanhf(x):
    a = -x if x < 0.0 else x
    if a > 9.0:
        y = 1.0
    elif a < 0.25:
        z = _f(a * a)
        q = _F_T9
        for c in (_F_T7, _F_T5, _F_T3):
            q = _f(_f(q * z) + c)
        y = _f(a + _f(_f(a * z) * q))
    else:
        e = expf(_f(a + a))
        y = _f(1.0 - _f(2.0 / _f(e + 1.0)))
    return -y if x < 0.0 else y


def sinf(x):
    if x != x or x > 300.0 or x < -300.0:
        return _f(x - x)
    t = _f(x * _F_TWO_OVER_PI)
    k = _trunc(_f(t + (0.5 if t >= 0.0 else -0.5)))
    kf = float(k)
    r = _f(x - _f(kf * _F_PIO2_1))
    r = _f(r - _f(kf * _F_PIO2_2))
    r = _f(r - _f(kf * _F_PIO2_3))
    z = _f(r * r)
    if k & 1 == 0:
        p = _F_S9
        for c in (_F_S7, _F_S5, _F_S3):
            p = _f(_f(p * z) + c)
        p = _f(r + _f(_f(r * z) * p))
    else:
        p = _F_C8
        for c in (_F_C6, _F_C4, -0.5):
            p = _f(_f(p * z) + c)
        p = _f(1.0 + _f(z * p))
    return p if k & 2 == 0 else -p


_F_LOG2E = _f(1.44269502)
_F_LN2_HI = _f(0.693145752)
_F_LN2_LO = _f(1.42860677e-06)
_F_E7 = _f(0.000198412701)
_F_E6 = _f(0.00138888892)
_F_E5 = _f(0.00833333377)
_F_E4 = _f(0.0416666679)
_F_E3 = _f(0.166666672)
_F_T9 = _f(0.0218694881)
_F_T7 = _f(-0.0539682545)
_F_T5 = _f(0.13333334)
_F_T3 = _f(-0.333333343)
_F_TWO_OVER_PI = _f(0.636619747)
_F_PIO2_1 = _f(1.57080078)
_F_PIO2_2 = _f(-4.45358455e-06)
_F_PIO2_3 = _f(-8.70551631e-10)
_F_S9 = _f(2.75573188e-06)
_F_S7 = _f(-0.000198412701)
_F_S5 = _f(0.00833333377)
_F_S3 = _f(-0.166666672)
_F_C8 = _f(2.48015876e-05)
_F_C6 = _f(-0.00138888892)
_F_C4 = _f(0.0416666679)
_F_FLT_MAX = _f(3.40282347e+38)
_F_SQRT2 = _f(1.41421354)
_F_L9 = _f(0.111111112)
_F_L7 = _f(0.142857149)
_F_L5 = _f(0.200000003)
_F_L3 = _f(0.333333343)
_F_3_4 = _f(3.4000001)
_F_0_005 = _f(0.00499999989)
_F_SELU_L = _f(1.05070102)
_F_SELU_LA = _f(1.75809932)
_F_0_2 = _f(0.200000003)
_F_1E_7 = _f(1.00000001e-07)
_F_INPUT_SCALE = _f(0.00066666666)
_F_MAP_A = _f(1.10000002)
_F_MAP_B = _f(2.0)
_F_MAP_TAU = _f(1.0)
_F_HEADING_LSB = _f(9.99999975e-05)
_F_HEAD_MAX = _f(3.14159274)
_F_HEAD_OVERRIDE = _f(1.0)
_F_ALPHA = _f(0.449999988)
_F_DT = _f(0.0833333358)
_F_TWO_PI = _f(6.28318548)
_F_OFFSET_SCALE = _f(0.200000003)
_F_SERVO_PER_RAD = _f(10000.0)
_F_YAW_TO_RAYS = _f(0.00190985936)
_F_HALF_PI = _f(1.57079637)
_F_GOAL_SCALE = _f(0.000199999995)
_F_PHI0_SLEW = _f(0.300000012)


# (activation, aggregation, bias, response, first connection, count) per node, in order
NODES = [
    (0, 0, _f(1.55086303), _f(1.0), 0, 16),  # node 0
    (1, 0, _f(-0.201262593), _f(1.0), 16, 1),  # node 13
    (0, 0, _f(0.0908489078), _f(1.0), 17, 19),  # node 1
]
SOURCE = [
    1, 2, 4, 5, 6, 10, 11, 12, 13, 14, 15, 18, 20, 21, 24, 25,
    22, 0, 2, 3, 4, 5, 6, 9, 10, 11, 12, 13, 15, 16, 17, 19,
    23, 24, 26, 28,
]
WEIGHT = [_f(w) for w in (
    0.781055748, 0.137756586, 2.2432158, -0.932708502, -0.0644452348, 0.490149707, -0.820418596, -1.13043439,
    0.113194674, -0.374395013, 0.21402365, -0.366215318, -0.50570488, 0.135007039, -0.761518538, 0.718392789,
    1.33562064, 0.43822214, 1.00144172, 0.627470076, 0.0263717268, -0.0231903773, 2.34226775, 0.179534018,
    0.19118464, 0.184921354, -0.284965873, -0.483990937, -0.174041301, -0.0903297067, -0.627763212, -1.04540765,
    -0.552347898, -1.7850486, -0.866610825, -0.986377001,
)]
OUTPUT_INDEX = [27, 29]


def _act_identity(z):
    return z


def _act_relu(z):
    return z if z > 0.0 else 0.0


def _agg_sum(xs):
    s = 0.0
    for x in xs:
        s = _f(s + x)
    return s


_ACT = [_act_identity, _act_relu]
_AGG = [_agg_sum]


def net_eval(inputs):
    """The network: 27 floats in (rounded to float32), 2 float32 out."""
    if len(inputs) != 27:
        raise ValueError("net_eval takes 27 inputs, not %d" % len(inputs))
    v = [_f(float(x)) for x in inputs]
    for act, agg, bias, response, first, count in NODES:
        xs = [_f(v[SOURCE[k]] * WEIGHT[k]) for k in range(first, first + count)]
        t = _f(response * _AGG[agg](xs))
        t = _f(bias + t)
        v.append(_ACT[act](t))
    return [v[i] if i >= 0 else 0.0 for i in OUTPUT_INDEX]

# The training task this controller was exported for (its sha256 is in the provenance):
# the simulator side of snake-sil runs this task.
TASK_JSON = '{"collision": {"separation_s": 1.0}, "episode": {"goal_radius_eval_m": 0.5, "goal_radius_train_m": 0.5, "max_collisions": 6, "max_steps": 20000, "no_progress_min_m": 0.2, "no_progress_window_steps": 120}, "fitness": {"beta_c": 3.0, "beta_p": 20.0, "epsilon_m": 0.005, "gamma": 20.0, "goal_bonus": 2000.0, "lambda_live": 0.05, "x_max_m": 3.5, "x_min_m": -0.5}, "gait": {"alpha_rad": 0.45, "delta_rad": 0.5235987755982988, "offset_joints": "all", "offset_scale": 0.2}, "head_angle": {"max_deg": 180.0, "override_phi0": 1.0}, "inputs": {"goal_range_m": 5.0, "sector_range_m": 1.5, "sectors": 24, "set": "nav"}, "lidar": {"backend": "analytic", "max_range_m": 5.0, "mount_height_m": 0.1}, "mapping": {"a": 1.1, "b": 2.0, "phi0_slew": 0.3, "tau": 1.0}, "physics": {"control_period_s": 0.08333333333333333, "gravity_m_s2": 9.81, "physics_hz": 60, "routing_step_s": 0.01, "solver_iterations": 25}}'
INPUT_SET = "nav"
PROXIMITY_RANGE_MM = 1500
SERVO_LIMIT = 7853
JOINT_PHASE = [_f(p) for p in (0.0, 0.52359879, 1.04719758, 1.57079637, 2.09439516, 2.61799383, 3.14159274, 3.66519141,)]
SECTORS = 24
RAYS_PER_SECTOR = 5
GOAL_RANGE_MM = 5000


def inputs_from_sensors(ranges_mm, goal):
    """snake_ctrl_inputs of the C (input set nav): the used rays turned into the body frame
    by the head's yaw, the minimum of each sector as a proximity; sin and cos of the goal
    bearing; the goal distance over its range, capped at 1."""
    bearing, distance, yaw = (int(v) for v in goal)
    s = _f(float(yaw) * _F_YAW_TO_RAYS)
    shift = _trunc(_f(s + (0.5 if s >= 0.0 else -0.5)))
    out = []
    for k in range(SECTORS):
        m = PROXIMITY_RANGE_MM
        for j in range(k * RAYS_PER_SECTOR - RAYS_PER_SECTOR // 2, (k + 1) * RAYS_PER_SECTOR - RAYS_PER_SECTOR // 2):
            mm = int(ranges_mm[(j - shift) % 120])
            if mm < m:
                m = mm
        out.append(_f(1.0 - _f(float(m) * _F_INPUT_SCALE)))
    b = _f(float(bearing) * _F_HEADING_LSB)
    d = min(distance, GOAL_RANGE_MM)
    out.append(sinf(b))
    out.append(sinf(_f(b + _F_HALF_PI)))
    out.append(_f(float(d) * _F_GOAL_SCALE))
    return out


class Controller:
    """The controller layer of the C: ``step(ranges_mm, heading, goal) -> servo counts``.

    ``goal`` is GOAL_VECTOR's (bearing, distance mm, head yaw).
    ``net`` replaces this file's network by another that computes the same bits (the
    trainer's vectorised evaluation of a folded network); ``step(..., inputs=)`` takes the
    network inputs precomputed the way this file computes them.
    """

    def __init__(self, net=None):
        self.net = net_eval if net is None else net
        self.theta = 0.0
        self.omega = 0.0
        self.phi0 = 0.0

    def step(self, ranges_mm, heading, goal=None, inputs=None):
        if len(ranges_mm) != 120:
            raise ValueError("step takes 120 ranges, not %d" % len(ranges_mm))
        if inputs is None:
            if goal is None:
                raise ValueError("this controller (input set nav) needs the goal vector")
            inputs = inputs_from_sensors(ranges_mm, goal)
        o = [0.0 if v != v else v for v in self.net(inputs)]
        omega = _f(_F_MAP_A + _f(_F_MAP_B * _f(1.0 / _f(1.0 + expf(-_f(o[0] / _F_MAP_TAU))))))
        phi0 = tanhf(_f(o[1] / _F_MAP_TAU))
        return self.gait_step(omega, phi0, heading)

    def gait_step(self, omega, phi0, heading):
        """The controller after the network: the slew limit, the gait phase,
        the serpenoid and the servo counts. ``omega`` and ``phi0`` are rounded to float32 (the
        network's own are already): the simulator's SnakeEnv.step(omega, phi0) enters here."""
        omega = _f(omega)
        phi0 = _f(phi0)
        lo = _f(self.phi0 - _F_PHI0_SLEW)
        hi = _f(self.phi0 + _F_PHI0_SLEW)
        if phi0 < lo:
            phi0 = lo
        elif phi0 > hi:
            phi0 = hi
        self.omega = omega
        self.phi0 = phi0
        self.theta = _f(self.theta + _f(omega * _F_DT))
        if self.theta >= _F_TWO_PI:
            self.theta = _f(self.theta - _F_TWO_PI)
        offset = _f(phi0 * _F_OFFSET_SCALE)
        servo = []
        for i in range(8):
            target = _f(_F_ALPHA * sinf(_f(self.theta - JOINT_PHASE[i])))
            if True:
                target = _f(target + offset)
            q = _f(target * _F_SERVO_PER_RAD)
            counts = _trunc(_f(q + (0.5 if q >= 0.0 else -0.5)))
            servo.append(max(-SERVO_LIMIT, min(SERVO_LIMIT, counts)))
        return servo
