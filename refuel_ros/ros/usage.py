"""`--help` of every node executable: usage, parameters and topics from the node module's own
tables (PARAMETERS, TOPICS, SERVICES), printed before rclpy starts."""
import sys

HELP_FLAGS = ('-h', '--help')


def wants_help(argv):
    """-h/--help before --ros-args (after it, the arguments are rcl's)."""
    args = argv[1:]
    if '--ros-args' in args:
        args = args[:args.index('--ros-args')]
    return any(a in HELP_FLAGS for a in args)


def usage(module, name):
    """The help text of a node module."""
    doc = (module.__doc__ or '').strip()
    lines = [doc, '', f'usage: ros2 run refuel_ros {name} [--ros-args -p NAME:=VALUE ...]',
             f'   or: {name} [--ros-args ...]   (the console script, without a ROS install)',
             '', 'parameters (a double also takes an integer: -p rate_hz:=100):']
    for key, (default, descriptor) in module.PARAMETERS.items():
        flag = ' [read-only]' if descriptor.read_only else ''
        lines.append(f'  {key:22s} {default!r:>18}  {descriptor.description}{flag}')
    lines += ['', 'topics:']
    lines += [f'  {direction:3s} {topic:28s} {msgtype:36s} {text}'
              for topic, msgtype, direction, text in module.TOPICS]
    services = getattr(module, 'SERVICES', ())
    if services:
        lines += ['', 'services:']
        lines += [f'  {srv:28s} {srvtype:36s} {text}' for srv, srvtype, text in services]
    return '\n'.join(lines) + '\n'


def print_usage(module, name):
    sys.stdout.write(usage(module, name))
    return 0
