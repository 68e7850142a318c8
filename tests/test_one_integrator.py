"""The quarter car on the one integrator of the mechanics (issue 21; theory §9.7, §10.2): oracles.

Since issue 21 the quarter car's direct transmission (any law) runs on the corners' integrator
(:func:`regensus.mechanics.corners_kernel.integrate_corners`, the quarter car as the one-corner vehicle); the
former quarter-car integrator ``integrate_foh`` is deleted. Oracles:

1. main's ``integrate_foh`` (commit 256f081, the last with it), recorded: ``simulate_nonlinear(car, BUMP, 1.5,
   1000.0, law=law)`` of the three cars below run with ``PYTHONPATH=/work/main/src`` (the script printed the step
   counts, every 75th sample of ``states`` = [x_s, v_s, x_u, v_u] [m, m/s], each state's peak over all samples,
   the ledger's rows [J] and, with a law, the mean EM damping [N·s/m]; repr, 17 digits);
2. independent: scipy's ``solve_ivp`` DOP853 on a numpy right-hand side written here from theory §10.1;
3. structure: one integrator (``integrate_foh`` is gone) and the warm-up still reaches it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from regensus.mechanics import nonlinear_kernel as nk
from regensus.mechanics.control_laws import DampingLaw
from regensus.mechanics.nonlinear import simulate_nonlinear, simulate_nonlinear_samples
from regensus.mechanics.quarter_car import QuarterCar
from regensus.roads.deterministic import Bump

pytestmark = pytest.mark.filterwarnings("ignore::regensus.errors.PlausibilityWarning")

BUMP = Bump(0.06, 2.0, 10.0, 0.1)
CARS = {
    "friction_stops_bilinear": (
        dict(F_c=40.0, stroke_max=0.03, k_stop=2e5, c_s_comp=800.0, c_s_reb=2000.0),
        None,
    ),
    "add_cstop": (
        dict(F_c=20.0, stroke_max=0.03, k_stop=2e5, c_stop=3000.0),
        DampingLaw("add", (4000.0,), c_min=200.0, c_max=4000.0),
    ),
    "skyhook": (dict(F_c=20.0), DampingLaw("skyhook", (2500.0,), c_min=0.0, c_max=4000.0)),
}
LEDGER = (
    "road_work_j",
    "dissipated_damper_j",
    "dissipated_motor_j",
    "dissipated_friction_j",
    "dissipated_tire_j",
    "dissipated_stop_j",
)

# main's integrate_foh at 256f081 (oracle 1; see the module's docstring for how these were made)
REFERENCE = {
    "friction_stops_bilinear": dict(
        peak=[0.046890949403706514, 0.5358724605209163, 0.059841193622827096, 1.077879724267158],
        steps=(1609, 41, 6),
        ledger={
            "road_work_j": 324.543365030203,
            "dissipated_damper_j": 161.065643973244,
            "dissipated_motor_j": 155.95607080027716,
            "dissipated_friction_j": 7.521643294290895,
            "dissipated_tire_j": 0.0,
            "dissipated_stop_j": 0.0,
        },
        states=[
            (0, 0.0, 0.0, 0.0, 0.0),
            (75, 0.0, 0.0, 0.0, 0.0),
            (150, 0.0017266396011647875, 0.13122807611464174, 0.015127940524893472, 0.8678310949298776),
            (225, 0.031215923519357248, 0.5145685024520034, 0.05971804810055141, 0.06992114421439752),
            (300, 0.04383542006132488, -0.2503342051314562, 0.007482774047027299, -0.5497516596454949),
            (375, 0.016992574545566307, -0.36613738650140043, -0.0028835584483351204, -0.04170723035640528),
            (450, -0.005783957382645855, -0.2363231149852705, -0.003185388468337421, -0.014694814509047999),
            (525, -0.018017970807296765, -0.09056283035614601, -0.0030586187693991524, 0.008896755901021142),
            (600, -0.020110797537350365, 0.026662327310781678, -0.0020289738214931178, 0.023566760301523958),
            (675, -0.01578005442704316, 0.07658954018640383, -0.00035257103076019846, 0.012508048433376702),
            (750, -0.009862966384030565, 0.07602549621038326, 0.00032885209581745366, 0.005919409340655557),
            (825, -0.0048879438196886135, 0.054835898806250005, 0.0005650066349738607, 0.0008413342136319265),
            (900, -0.0017262320966449842, 0.029816291594873544, 0.0005178677498447823, -0.0017365793571288148),
            (975, -0.0002781916406232854, 0.010128241499760786, 0.00034151268120033104, -0.0029062588209153506),
            (1050, 3.628538640382594e-05, 5.007391762943443e-05, 0.00010137732240970824, -0.0029721793340211845),
            (1125, -3.979900642655399e-05, -0.0010965012584784395, -2.9114126367486583e-05, -0.00041460855198535636),
            (1200, -7.571656468222522e-05, 5.920263448587917e-05, -1.6252253239828934e-05, 0.0003691363539427585),
            (1275, -5.6030135404715175e-05, 0.0003263980507434726, 2.3091359131767578e-06, 0.00011380778731223482),
            (1350, -3.71604502738317e-05, 0.00016598338389899227, 3.5080283886723656e-06, -4.235477510845124e-05),
            (1425, -2.8800726146989986e-05, 7.888190374328121e-05, 5.240428263255137e-07, -2.3922276047468364e-05),
            (1500, -2.3289131932250806e-05, 7.241088209010627e-05, -1.3225373304462384e-08, 3.780928356970883e-06),
        ],
    ),
    "add_cstop": dict(
        peak=[0.05082937635772874, 0.47420885661766904, 0.05795179026027356, 1.8835409558668406],
        steps=(2219, 340, 5),
        ledger={
            "road_work_j": 166.84249336577946,
            "dissipated_damper_j": 0.0,
            "dissipated_motor_j": 75.77446236690342,
            "dissipated_friction_j": 4.291886145979644,
            "dissipated_tire_j": 0.0,
            "dissipated_stop_j": 86.74149037670816,
        },
        c_mean=2362.025316455696,
        states=[
            (0, 0.0, 0.0, 0.0, 0.0),
            (75, 0.0, 0.0, 0.0, 0.0),
            (150, 0.0008263035295863322, 0.058667781042422526, 0.020755426188050582, 1.209684863669684),
            (225, 0.024003213695291667, 0.4685225464582095, 0.057425753189439946, 0.17808177987034218),
            (300, 0.04941759934929874, 0.12992397805429648, 0.01133526927439557, 0.28061057612049517),
            (375, 0.040842265575198614, -0.32597978723373494, 0.005590821771598038, -0.21929865240140245),
            (450, 0.015049489068536875, -0.2864722992953627, -0.004500469666416857, 0.02690264813466296),
            (525, -0.0014028170849381357, -0.1970011044354074, 0.0031182388409756526, 0.004429405412480573),
            (600, -0.015223447665742752, -0.15308805106121154, -0.000499704388681334, 0.12434937002456493),
            (675, -0.023573349760677733, -0.05987787525428765, -0.0029378868344831902, 0.0955425410225855),
            (750, -0.024204349575975503, 0.03669828766883509, -0.0022188882263179475, 0.018114795709120134),
            (825, -0.018829759592923573, 0.09337894522948907, -0.0003728901720531567, 0.017459276361097856),
            (900, -0.011736343706674746, 0.08943725464068554, 0.00045778058939981636, 0.0060012912310590414),
            (975, -0.00595869787838332, 0.06310135629070504, 0.0006560314947830149, 1.8373620452810808e-05),
            (1050, -0.0022975546609069536, 0.035296907015655916, 0.000551627704890564, -0.0023338004430161546),
            (1125, -5.8349341998477145e-05, 0.02886310578216076, -0.00011646054005257091, 0.03263994876037711),
            (1200, 0.0018614923374309948, 0.02016791430873822, 2.838233463284805e-05, 0.007777987477943554),
            (1275, 0.0028838422508750726, 0.005604471058547415, 0.0002713649892075819, -0.004592460180581979),
            (1350, 0.0028114968400220096, -0.006706524519238247, 0.0002106917571620625, -0.0038486242210917783),
            (1425, 0.0021028598981936474, -0.010465580328477504, -2.233319463725015e-05, -0.0016166172498513457),
            (1500, 0.001392749392809922, -0.008091957718522579, -7.021817821393647e-05, -2.867244839359458e-05),
        ],
    ),
    "skyhook": dict(
        peak=[0.028819219810501923, 0.210219051063333, 0.06497124028785445, 1.4212539403847146],
        steps=(2161, 186, 0),
        ledger={
            "road_work_j": 60.82435837497164,
            "dissipated_damper_j": 0.0,
            "dissipated_motor_j": 55.78450604517546,
            "dissipated_friction_j": 5.03835406883022,
            "dissipated_tire_j": 0.0,
            "dissipated_stop_j": 0.0,
        },
        c_mean=1803.0242769090582,
        states=[
            (0, 0.0, 0.0, 0.0, 0.0),
            (75, 0.0, 0.0, 0.0, 0.0),
            (150, 0.0007053285538048179, 0.048263627181193904, 0.02154925864559051, 1.2633626709168155),
            (225, 0.01073850123213571, 0.20164309732774116, 0.049266328269332985, -0.7157046609590153),
            (300, 0.02436783350203305, 0.12087663493728436, -0.00535305874502665, -0.274844925279608),
            (375, 0.028753510651809533, -0.015159298433868219, 0.00014227866229279506, -0.566837931946311),
            (450, 0.024024413065516854, -0.11729343604101791, 0.004885041348517045, -0.4525672492918382),
            (525, 0.013344356166524445, -0.14761800255975857, 0.003969928766860496, -0.11614017204446442),
            (600, 0.0017913476229195911, -0.1317126608436616, -0.000659091454015414, 0.08121042433288002),
            (675, -0.005921668376876875, -0.07054028882611581, -0.001841272019242018, 0.04906566412304876),
            (750, -0.008989335773023098, -0.014436089519187257, -0.0014494871406755942, 0.0052176195793336225),
            (825, -0.008420413412299344, 0.02364016249128147, -0.0005436506805708584, 0.0025282080221482248),
            (900, -0.006049145925939947, 0.03653007001354741, -0.00010088056633702808, -0.0008921723161771261),
            (975, -0.0033022244835268053, 0.03467584188713378, 0.00020843953528755404, -0.001673675346912885),
            (1050, -0.0010455340873861325, 0.02462002419154921, 0.00034279022322580496, 0.00019018569218884416),
            (1125, 0.0003392480167204031, 0.01252805270824662, 0.00030002606627134063, 0.0019397962451289466),
            (1200, 0.000881427698622418, 0.0028663903878668163, 0.00015094061382589855, 0.0002018842696336908),
            (1275, 0.0008875017570231299, -0.002055486335186926, 6.130537714577203e-05, -0.0009880283215663206),
            (1350, 0.0006698344613173555, -0.0033079572562782385, 1.7588006877603538e-06, -0.0003019338780506791),
            (1425, 0.000429861311034167, -0.0029537336647859243, -1.6508089678714214e-05, -0.00013100598186373133),
            (1500, 0.00023885862724625035, -0.002114794477621148, -1.9562232484377073e-05, 1.1885415177013302e-05),
        ],
    ),
}


def _run(name, road_scale=1.0):
    over, law = CARS[name]
    car = QuarterCar.from_preset("li2019_car", **over)
    res = simulate_nonlinear(car, BUMP, 1.5, 1000.0, law=law)
    if road_scale != 1.0:
        res = simulate_nonlinear_samples(car, res.time_s, res.road_m * road_scale, law=law)
    return car, law, res


def _recorded_error(name, res) -> float:
    ref = REFERENCE[name]
    rows = np.array(ref["states"])
    got = res.states[rows[:, 0].astype(int)]
    return float(np.max(np.max(np.abs(got - rows[:, 1:]), axis=0) / np.array(ref["peak"])))


def test_friction_stops_bilinear_is_the_former_integrator():
    # oracle 1. Without a law the step sequence is the former one (steps, rejections, stop contacts equal) and the
    # only difference is the rounding of the accelerations (M⁻¹ products against the closed form): states to
    # 1e-12 of each state's peak (the brief; measured 1.0e-15), ledger rows to 1e-12 relative (measured 2e-15)
    _, _, res = _run("friction_stops_bilinear")
    ref = REFERENCE["friction_stops_bilinear"]
    assert (res.steps, res.rejected_steps, res.stop_contacts) == ref["steps"]
    assert ref["steps"][2] > 0  # the stop events are exercised
    assert _recorded_error("friction_stops_bilinear", res) < 1e-12
    for row in LEDGER:
        assert getattr(res.energy, row) == pytest.approx(ref["ledger"][row], rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", ["skyhook", "add_cstop"])
def test_a_law_is_the_former_integrator_within_its_own_rounding_spread(name):
    # oracle 1 with a switching law. Skyhook's c = −c_sky v_s / ṡ (clipped) and ADD's on/off amplify rounding: the
    # run against itself with its road scaled by 1 ± 1, 2 ulp differs by 3.5e-12 (skyhook) and 5.6e-8 (ADD, whose
    # switches move a step: 2220 steps against the recorded 2219) of the peak (measured). The recorded run must
    # lie within 3x that spread (measured 1.2e-12 and 2.5e-8); the 1e-12 of the brief holds without a law (above).
    # The EM energy to 1e-6 relative (the ledger's bound) and the mean EM damping to 1e-6 relative.
    _, _, res = _run(name)
    spread = max(_peak_spread(res, _run(name, 1.0 + f * 2**-52)[2]) for f in (1, -1, 2))
    assert spread > 0.0  # the spread is measurable
    assert _recorded_error(name, res) <= 3.0 * spread
    ref = REFERENCE[name]
    assert res.energy.dissipated_motor_j == pytest.approx(ref["ledger"]["dissipated_motor_j"], rel=1e-6)
    assert float(np.mean(res.em_damping_signal)) == pytest.approx(ref["c_mean"], rel=1e-6)
    assert res.energy.relative_residual < 1e-6  # the ledger closes (NONLINEAR_LEDGER_BOUND)


def _peak_spread(a, b) -> float:
    return float(np.max(np.max(np.abs(a.states - b.states), axis=0) / np.max(np.abs(b.states), axis=0)))


def _numpy_rhs(car: QuarterCar, law):
    """ẏ of y = [x_s, v_s, x_u, v_u] from theory §10.1 (bilinear damper, EM damper or a skyhook law, friction
    F_c tanh(v/v_ε), stops k_stop (|s| − s_max)₊ sign s, inerter b between body and wheel), written here."""
    p = car.params
    b, ms, mu = p.inertance, p.m_s, p.m_u
    M = np.array([[ms + b, -b], [-b, mu + b]])
    s_max = math.inf if p.stroke_max is None else p.stroke_max

    def rhs(t, y, g0, slope):
        s, v = y[2] - y[0], y[3] - y[1]
        c_lin = (p.c_s_comp if v > 0 else p.c_s_reb) if p.c_s_comp is not None else p.c_s
        if law is None:
            c_e = p.em_damping
        else:  # skyhook: the force −c_sky v_s asked of the damper, clipped to [c_min, c_max]
            c_e = law.c_min if abs(v) <= 1e-9 else min(max(-law.gains[0] * y[1] / v, law.c_min), law.c_max)
        over = abs(s) - s_max
        f = (
            p.k_s * s
            + (c_lin + c_e) * v
            + p.F_c * math.tanh(v / p.friction_smoothing_m_s)
            + (math.copysign(p.k_stop * over, s) if over > 0 else 0.0)
        )
        tire = p.k_t * (g0 + slope * t - y[2])
        a = np.linalg.solve(M, [f, tire - f])
        return [y[1], a[0], y[3], a[1]]

    return rhs


@pytest.mark.parametrize("name", ["friction_stops_bilinear", "skyhook"])
def test_against_dop853_on_an_independent_right_hand_side(name):
    # oracle 2: scipy's DOP853 (rtol 1e-11, atol 1e-13) interval by interval on the same piecewise-linear road,
    # over the bump's first 0.6 s (the stop contacts of the first case fall inside): 1e-6 of each state's peak
    # (the bound for the full car; measured 1.0e-7 and 1.4e-7, on the wheel velocity: DOP853 steps across the
    # kinks, the stops' and the bilinear damper's and the law's switch at ṡ = 0, without locating them)
    car, law, res = _run(name)
    rhs = _numpy_rhs(car, law)
    n = 600
    g, hs = res.road_m, 1.0 / 1000.0
    y = res.states[0].copy()
    out = [y]
    for k in range(n):
        sl = (g[k + 1] - g[k]) / hs
        y = solve_ivp(rhs, (0.0, hs), y, method="DOP853", rtol=1e-11, atol=1e-13, args=(g[k], sl)).y[:, -1]
        out.append(y)
    ref = np.array(out)
    err = float(np.max(np.max(np.abs(res.states[: n + 1] - ref), axis=0) / np.max(np.abs(ref), axis=0)))
    assert err < 1e-6


def test_one_integrator():
    # structure: the quarter car's former integrator and its right-hand side are gone (one integrator for the
    # direct transmission and the lossy screw, theory §10.1); the rectifier's kernel remains (its extra state)
    assert not hasattr(nk, "integrate_foh") and not hasattr(nk, "_rhs")
    assert hasattr(nk, "integrate_rectifier") and not hasattr(nk, "integrate_screw") and not hasattr(nk, "_rhs_screw")


# ----------------------------------------------------------------------------- the lossy screw on the one integrator
# main's integrate_screw (at 27a2e95, the last with it) recorded as oracle 1 above: ``simulate_nonlinear(car, BUMP, 1.5,
# 1000.0)`` of li2019_car with the overrides below, PYTHONPATH=/work/main/src (steps (accepted, rejected, stop events,
# direction switches), each state's peak, the ledger's rows, every 150th sample of the states; repr, 17 digits)
SCREW_CARS = {
    "screw": dict(eta_screw_fwd=0.9, eta_screw_back=0.8),
    "screw_friction_stops": dict(
        eta_screw_fwd=0.85, eta_screw_back=0.7, F_c=30.0, stroke_max=0.03, k_stop=2e5, c_stop=2000.0
    ),
}
SCREW_REFERENCE = {
    "screw": dict(
        steps=(1512, 0, 0, 8),
        peak=[0.038296045527286125, 0.3965383383361323, 0.06419096831359242, 1.1289188296572097],
        ledger={
            "road_work_j": 214.7677668564288,
            "dissipated_damper_j": 0.0,
            "dissipated_motor_j": 193.20246256181204,
            "dissipated_friction_j": 0.0,
            "dissipated_tire_j": 0.0,
            "dissipated_screw_j": 21.491333808381317,
        },
        states=[
            (0, 0.0, 0.0, 0.0, 0.0),
            (150, 0.0014797099943876946, 0.11323602370141032, 0.016503137210247824, 0.9394305745970034),
            (300, 0.038240186493234254, -0.02022186114012046, 0.0004048128394849503, -0.3286913468626555),
            (450, 0.018466388928973985, -0.20461026537029015, 0.0007817997496271888, -0.026701608984729907),
            (600, -0.008901768948541366, -0.12423478055943821, -0.0018387664194089706, -0.004185321414104146),
            (750, -0.015064779801702665, 0.0342438329208463, -0.00133282579330392, 0.00934983560634376),
            (900, -0.004331698782987208, 0.08595121157361528, 0.00016436195024730648, 0.008322208205433676),
            (1050, 0.005344275575488104, 0.0334355225516297, 0.0008004025575438616, 5.9346980952310826e-05),
            (1200, 0.005483536650699927, -0.025272448248351592, 0.00039257334550900775, -0.004345447706376146),
            (1350, 0.0004678847717046319, -0.03275341709466873, -0.00018653967945679248, -0.0026379172553607964),
            (1500, -0.002609478259769748, -0.006301061769736725, -0.0003187183311179438, 0.0007135268416917368),
        ],
    ),
    "screw_friction_stops": dict(
        steps=(1635, 136, 7, 10),
        peak=[0.05011744667572253, 0.5277735289276283, 0.05967837960689685, 1.2089973399683749],
        ledger={
            "road_work_j": 265.39929638983904,
            "dissipated_damper_j": 0.0,
            "dissipated_motor_j": 193.79940899947923,
            "dissipated_friction_j": 6.427371298358701,
            "dissipated_tire_j": 0.0,
            "dissipated_screw_j": 34.25701443181074,
            "dissipated_stop_j": 30.897967167604556,
        },
        states=[
            (0, 0.0, 0.0, 0.0, 0.0),
            (150, 0.0015783172251953154, 0.11909927134345089, 0.01605932750083183, 0.9262572873952895),
            (300, 0.04963633329110968, -0.08575487122997331, 0.010220171580388834, 0.03572560194658694),
            (450, 0.0033857654258042016, -0.3133939974498903, -0.0017392846027816954, -0.050357567652118435),
            (600, -0.02445827395484227, -0.04334511166273793, -0.0030506320441953364, 0.0110238475619942),
            (750, -0.015724458210617707, 0.1211975061662098, -0.0005948820990234296, 0.01709139906248805),
            (900, 0.0019238343669441863, 0.08953372971053547, 0.0010285920998787542, 0.0046568492682565405),
            (1050, 0.007867998103550395, -0.007554075827364208, 0.0008455318617647468, -0.00871722358836903),
            (1200, 0.0036587665562818465, -0.03628408458980877, -3.985069083369446e-05, -0.003734943765569115),
            (1350, -0.0006027455266486505, -0.016195085700523002, -0.0003224858207178509, 1.3693714050976082e-06),
            (1500, -0.001217760514142983, 0.003986316549493663, -7.187590812811996e-05, 0.0018381536004189057),
        ],
    ),
}


def _screw_run(name):
    car = QuarterCar.from_preset("li2019_car", **SCREW_CARS[name])
    return simulate_nonlinear(car, BUMP, 1.5, 1000.0)


@pytest.mark.parametrize(("name", "tol"), [("screw", 1e-12), ("screw_friction_stops", 1e-6)])
def test_lossy_screw_is_the_former_integrator(name, tol):
    # oracle 1 for the screw's direction mode on the corners' integrator. Without stops the step and switch sequence
    # is the former one (equal counts) and the states agree to 1e-12 of each state's peak (measured 2e-16), the
    # ledger rows to 1e-12 relative. With friction, stops and their damping the contact and switch events retake
    # different steps (the corners' error norm over 9 slots, the former over 11: 1639 steps against 1635): states to
    # 1e-6 of the peak and the ledger rows to 1e-6 relative, the ledger's own bound (NONLINEAR_LEDGER_BOUND; measured
    # 2.1e-7 of the peak and 2.9e-7 on the stops' dissipation; against the same run at rtol 1e-12 the new run is off
    # by 1.4e-7 of the peak, the former by 3.0e-7: the difference is the former's own error at rtol 1e-9)
    res = _screw_run(name)
    ref = SCREW_REFERENCE[name]
    if tol < 1e-9:
        assert (res.steps, res.rejected_steps, res.stop_contacts, res.screw_switches) == ref["steps"]
    assert res.screw_switches > 0 and res.screw_switches == ref["steps"][3]
    peak = np.array(ref["peak"])
    for k, *x in ref["states"]:
        assert np.max(np.abs(res.states[k] - np.array(x)) / peak) < tol, k
    for row, value in ref["ledger"].items():
        assert getattr(res.energy, row) == pytest.approx(value, rel=tol, abs=1e-12), row
    assert res.energy.relative_residual < 1e-6
