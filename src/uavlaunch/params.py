"""Flat parameter vector shared by every integrator (model.md section 7).

The compiled physics functions take the launcher as one float64 array so that
numba compiles them once for every design. The index names below are the only
place the layout is defined; :func:`uavlaunch.launcher_params.pack` fills it.
"""

# gas and environment (model.md section 2)
K = 0            # heat capacity ratio [-]
R = 1            # gas constant [J/(kg K)]
P_ATM = 2        # ambient pressure, absolute [Pa]
T_ATM = 3        # ambient temperature [K]
G = 4            # gravity [m/s^2]
# tank (section 3)
V_T = 5          # tank volume [m^3]
P_T0 = 6         # initial tank pressure, absolute [Pa]
T_T0 = 7         # initial tank temperature [K]
# valve (section 2)
VALVE_KIND = 8   # 0: isentropic nozzle, 1: ISO 6358
S_VALVE = 9      # effective area [m^2] (kind 0)
C_VALVE = 10     # sonic conductance [m^3/(s Pa)] (kind 1)
B_VALVE = 11     # critical pressure ratio [-] (kind 1)
M_VALVE = 12     # subsonic index [-] (kind 1)
T_OPEN = 13      # opening time of the linear ramp [s] (0: instantaneous)
# cylinder (section 4)
A_P = 14         # piston area [m^2]
STROKE = 15      # stroke [m]
V_0 = 16         # dead volume [m^3]
# transmission (section 5)
RATIO = 17       # shuttle travel / piston travel [-]
ETA = 18         # efficiency [-]
BETA = 19        # cable angle below the rail [rad]
# rail and shuttle (section 6)
THETA = 20       # rail angle above horizontal [rad]
X_RAIL = 21      # shuttle travel to the rail end [m]
MASS = 22        # total moving mass, shuttle + payload [kg]
X_CG = 23        # combined centre of gravity [m]
Y_CG = 24
X_B = 25         # wheelbase: x of wheel station B [m]
R_WHEEL = 26     # wheel radius [m]
X_F = 27         # cable attachment (pull point) [m]
Y_F = 28
MU_S = 29        # static friction coefficient [-]
MU_K = 30        # kinetic friction coefficient [-]
M_PAYLOAD = 31   # payload mass [kg]
# model options
FRICTION_MODEL = 32  # 0: pull-coupled, 1: gravity-only
INLET_MOMENTUM = 33  # 0/1
PHI_INLET = 34       # inlet jet angle to the cylinder axis [rad]
# error-control scales (nominal size of each state, section 7)
SCALE_M = 35     # gas mass [kg]
SCALE_P = 36     # pressure [Pa]
SCALE_X = 37     # position [m]
SCALE_V = 38     # velocity [m/s]
SCALE_E = 39     # energy [J]

# derived constants, precomputed so the compiled hot path does no trigonometry
# or repeated powers (filled by simulation.pack from the fields above)
COS_BETA = 40
SIN_BETA = 41
COS_THETA = 42
SIN_THETA = 43
COS_PHI = 44
B_CRIT = 45      # nozzle critical pressure ratio (2/(k+1))^(k/(k-1))
C_CHOKED = 46    # gas.nozzle_constants
C_SUB = 47
C_TAIL = 48

N_PARAMS = 49

# state vector layout (section 7, plus the energy-audit integrals of section 8)
S_MT = 0     # tank gas mass [kg]
S_PT = 1     # tank pressure, absolute [Pa]
S_MC = 2     # cylinder gas mass [kg]
S_PC = 3     # cylinder pressure, absolute [Pa]
S_X = 4      # shuttle travel [m]
S_V = 5      # shuttle velocity [m/s]
S_WF = 6     # work done against rail friction [J]
S_WA = 7     # work done pushing the atmosphere off the piston's vented side [J]
S_WL = 8     # work lost in the transmission, (1 - eta) of the piston work [J]
S_WJ = 9     # work done by the inlet-jet momentum force (a source) [J]
N_STATES = 10

# stages (model.md section 1)
STAGE_HELD = 0     # stationary: held by static friction (or the rear stop)
STAGE_SLIDING = 1  # accelerating on the rail
STAGE_SEPARATED = 2

# auxiliary outputs of dynamics.evaluate
AX_MDOT = 0      # valve mass flow, + into the cylinder [kg/s]
AX_CHOKED = 1    # 1.0 when the valve flow is choked
AX_VJET = 2      # inlet jet speed [m/s]
AX_TT = 3        # tank temperature [K]
AX_TC = 4        # cylinder temperature [K]
AX_XP = 5        # piston position [m]
AX_VP = 6        # piston speed [m/s]
AX_FP = 7        # piston force (gas gauge pressure + jet) [N]
AX_TCABLE = 8    # cable tension at the shuttle [N]
AX_A = 9         # shuttle acceleration along the rail [m/s^2]
AX_N1 = 10       # normal force at wheel station A [N]
AX_N2 = 11       # normal force at wheel station B [N]
AX_F1 = 12       # friction force at station A [N]
AX_F2 = 13       # friction force at station B [N]
AX_ASTATIC = 14  # acceleration at impending slip with mu_s (breakaway test) [m/s^2]
AX_AFREE = 15    # free-flight acceleration of the payload along the rail [m/s^2]
AX_FJET = 16     # inlet momentum force on the piston [N]
AX_AREA = 17     # valve opening fraction [-]
N_AUX = 18
