"""sim_node's parameters, topics and services as --help and docs/node.md list them, and
what a live change of a parameter does."""
import copy

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult

from ..errors import RefuelError
from ..scenario import DEFAULT_SCENARIO
from .parameters import check_period, declare, describe


def _float_range(low, high, description, read_only=False):
    return describe(description, read_only, low, high)


LIVE_LIMITS = ('max_control_torque',)  # read-only after start unless allow_live_limits

PARAMETERS = {
    # name: (default, descriptor); allow_live_limits first: the limits' descriptors need it
    'allow_live_limits': (False, ParameterDescriptor(
        description='let max_control_torque be changed after start (by anyone on the domain)',
        read_only=True)),
    'name_check_s': (5.0, _float_range(0.0, 3600.0, 'wall seconds after start in which '
                                       'finding another node of this name stops this one',
                                       read_only=True)),
    'scenario': (DEFAULT_SCENARIO, ParameterDescriptor(
        description='built-in scenario name or path to a scenario .yaml', read_only=True)),
    'rate_hz': (100.0, _float_range(0.1, 10000.0, 'integration and output steps per sim '
                                    'second', read_only=True)),
    'real_time_factor': (1.0, _float_range(0.0, 1000.0, 'sim seconds per wall second; '
                                           '0 runs as fast as possible')),
    'lockstep': (False, ParameterDescriptor(
        description='wait for a command (control_torque, wheel_cmd or thruster_cmd) stamped '
        'with each step before the next',
        read_only=True)),
    'lockstep_timeout_s': (1.0, _float_range(0.001, 60.0, 'wall seconds to wait for the '
                                             'controller in lockstep before holding')),
    'publish_clock': (True, ParameterDescriptor(description='publish /clock every step')),
    'control_timeout_s': (1.0, _float_range(0.0, 3600.0, 'sim seconds after which a control '
                                            'torque or wheel command is dropped to zero '
                                            '(0: never)')),
    'max_control_torque': (10.0, _float_range(0.0, 1.0e6, 'control torque norm limit, N·m')),
    'wait_for_subscribers': (0, describe(
        'hold before step 0, publishing nothing, until every state topic has this many '
        'matched subscribers (1: a recorder started first gets the run from step 0)',
        integers=(0, 1000))),
    'start_paused': (False, ParameterDescriptor(
        description='hold at step 0 until refuel/pause is called with data: false (to set up '
        'recorders and viewers first)', read_only=True)),
    'duration_s': (0.0, _float_range(0.0, 1.0e9, 'sim seconds to run, 0 = until stopped',
                                     read_only=True)),
    'record': ('', ParameterDescriptor(description='log directory to write (rosbag2 MCAP) '
                                       'with every output and input; empty: none',
                                       read_only=True)),
    'state_reliability': ('reliable', ParameterDescriptor(
        description='QoS reliability of the state topics: reliable or best_effort',
        read_only=True)),
    'state_depth': (1000, describe(
        'history depth of the state topics: how many steps a slow reliable subscriber (a '
        'recorder) may fall behind before it loses any', integers=(1, 100000))),
    'status_period_s': (5.0, _float_range(0.0, 3600.0, 'wall seconds between status log '
                                          'lines (0: none)', read_only=True)),
    'markers_hz': (10.0, _float_range(0.0, 100.0, 'refuel/markers (the stack drawn for RViz '
                                      'and Foxglove) per wall second, at most; 0: none')),
}

TOPICS = (  # (name, type, out/in, content) for --help; relative names move with __ns
    ('refuel/attitude', 'geometry_msgs/QuaternionStamped', 'out', 'q of stack w.r.t. eci'),
    ('refuel/angular_velocity', 'geometry_msgs/Vector3Stamped', 'out', 'rad/s, stack axes'),
    ('refuel/euler_321', 'geometry_msgs/Vector3Stamped', 'out',
     'roll, pitch, yaw w.r.t. frame_id (lvlh or eci)'),
    ('refuel/mass_properties', 'geometry_msgs/InertiaStamped', 'out',
     'mass, COM (stack), inertia about the COM'),
    ('refuel/transfer', 'std_msgs/Float64MultiArray', 'out',
     'donor, receiver fuel (kg), flow (kg/s), moved (kg)'),
    ('refuel/torque/<source>', 'geometry_msgs/WrenchStamped', 'out',
     'about the COM, stack axes (mass_flow, control, environment, total)'),
    ('refuel/odometry', 'nav_msgs/Odometry', 'out', 'COM position in eci, attitude, twist'),
    ('refuel/angular_momentum', 'geometry_msgs/Vector3Stamped', 'out',
     'the whole system\'s H about its COM, N m s, eci (rigid + line, slosh, wheels, feed lines)'),
    ('refuel/energy', 'std_msgs/Float64MultiArray', 'out',
     'kinetic, rotational, slosh (and hinge) spring potential energy (J)'),
    ('refuel/slosh', 'std_msgs/Float64MultiArray', 'out',
     'slosh displacement (m) and rate (m/s) per tank and axis (with slosh)'),
    ('refuel/wheels', 'sensor_msgs/JointState', 'out',
     'wheel speed rel. body (rad/s) as velocity, motor torque (N m) as effort (with wheels)'),
    ('refuel/panels', 'sensor_msgs/JointState', 'out',
     'hinge angle (rad), rate (rad/s), spring and damper torque (N m) (with hinged panels)'),
    ('refuel/imu', 'sensor_msgs/Imu', 'out',
     'gyro (rad/s) and specific force (m/s^2) with noise, stack; no orientation (with an IMU)'),
    ('refuel/star_tracker', 'sensor_msgs/Imu', 'out',
     'measured q of stack w.r.t. eci with covariance; none in a Sun outage (with a tracker)'),
    ('refuel/markers', 'visualization_msgs/MarkerArray', 'out',
     'the stack drawn in eci axes about the COM, <= markers_hz'),
    ('/clock', 'rosgraph_msgs/Clock', 'out', 'sim time, every step (publish_clock)'),
    ('/diagnostics', 'diagnostic_msgs/DiagnosticArray', 'out', '1 Hz status'),
    ('refuel/control_torque', 'geometry_msgs/Vector3Stamped', 'in',
     'N m about the COM, frame_id stack or stack_com'),
    ('refuel/flow_rate_cmd', 'std_msgs/Float64', 'in', 'kg/s from donor to receiver'),
    ('refuel/wheel_cmd', 'sensor_msgs/JointState', 'in',
     'effort = motor torque (N m) per named wheel, stamped like control_torque'),
    ('refuel/thruster_cmd', 'sensor_msgs/JointState', 'in',
     'effort = on-time (s) in the coming step per named thruster, stamped'))
SERVICES = (
    ('refuel/reset', 'std_srvs/Trigger', 'back to the scenario\'s initial state'),
    ('refuel/pause', 'std_srvs/SetBool', 'data: true pauses, false runs'),
    ('refuel/step', 'std_srvs/Trigger', 'one step while paused'))


def declare_parameters(node):
    """Declare every parameter (the live limits read-only unless allow_live_limits, which
    is declared first); returns {name: value}, checked."""
    for name, (default, descriptor) in PARAMETERS.items():
        if name in LIVE_LIMITS:
            descriptor = copy.deepcopy(descriptor)
            descriptor.read_only = not node.get_parameter('allow_live_limits').value
        declare(node, name, default, descriptor)
    p = {name: node.get_parameter(name).value for name in PARAMETERS}
    if node.get_parameter('use_sim_time').value:
        raise RefuelError('sim_node produces sim time; do not set use_sim_time on it')
    if p['state_reliability'] not in ('reliable', 'best_effort'):
        raise RefuelError('state_reliability must be reliable or best_effort')
    check_period('status_period_s', p['status_period_s'])
    return p


def on_set_parameters(node, params):
    """A live change (ros2 param set, SetParameters): applied to the running node."""
    for param in params:
        if param.name == 'use_sim_time' and param.value:
            return SetParametersResult(
                successful=False, reason='sim_node produces sim time (/clock); it paces '
                'itself on the steady clock and cannot use it')
    for param in params:
        if param.name == 'real_time_factor':
            node.rtf = param.value
            node.schedule_from_now()
        elif param.name == 'lockstep_timeout_s':
            node.lockstep.timeout = param.value
        elif param.name == 'publish_clock':
            node.outputs.set_clock(param.value)
        elif param.name == 'control_timeout_s':
            node.commands.control_timeout = param.value
        elif param.name == 'max_control_torque':
            node.commands.max_torque = param.value
        elif param.name == 'markers_hz':
            node.outputs.markers_hz = param.value
    return SetParametersResult(successful=True)
