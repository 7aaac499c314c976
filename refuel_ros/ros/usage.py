"""`--help` of every node executable: usage, parameters and topics from the node module's own
tables (PARAMETERS, TOPICS, SERVICES), printed before rclpy starts."""
import sys

HELP_FLAGS = ('-h', '--help')


_VALUE_FLAGS = ('-p', '--param', '-r', '--remap', '--params-file', '-e', '--enclave',
                '--log-level', '--log-config-file', '--log-file-name')  # rcl's, take a value


def wants_help(argv):
    """-h/--help anywhere but as the value of a ROS flag (-p record:=--help is a path)."""
    args = argv[1:]
    return any(a in HELP_FLAGS and (i == 0 or args[i - 1] not in _VALUE_FLAGS)
               for i, a in enumerate(args))


def own_arguments(argv):
    """The arguments before --ros-args: the node's own (rcl takes the rest)."""
    args = argv[1:]
    return args[:args.index('--ros-args')] if '--ros-args' in args else args


def check_arguments(argv, name):
    """None to go on, or an exit status after printing why (--version, an unknown option)."""
    for arg in own_arguments(argv):
        if arg == '--version':
            from .. import __version__
            print(f'{name} (refuel_ros) {__version__}')
            return 0
        print(f'{name}: unknown argument {arg!r}; parameters go after --ros-args '
              f'(-p NAME:=VALUE); see {name} --help', file=sys.stderr)
        return 2
    return None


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
