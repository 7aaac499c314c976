"""sim_node's services: refuel/reset, refuel/pause and refuel/step (one step while paused)."""
from std_srvs.srv import SetBool, Trigger

from ..messages import stamp_ns


def create_services(node):
    """The three services, each guarded (an unexpected error answers success: false)."""
    for srv, name, handler in ((Trigger, 'refuel/reset', on_reset),
                               (SetBool, 'refuel/pause', on_pause),
                               (Trigger, 'refuel/step', on_step)):
        node.create_service(srv, name, node.guard(_bound(handler, node)))


def _bound(handler, node):
    def call(request, response):
        return handler(node, request, response)
    call.__name__ = handler.__name__  # what an error line names
    return call


def _holding(node, response):
    """A refusal while step 0 waits for its subscribers (wait_for_subscribers), else None."""
    if node.first is None:
        return None
    response.success = False
    response.message = (f'step 0 is held until every state topic has '
                        f'{node.wait_for_subscribers} subscriber(s)')
    return response


def on_reset(node, request, response):
    if _holding(node, response):
        return response
    t_before, paused = node.sim.t, node.paused
    node.recording.note_reset(stamp_ns(node.sim.t))  # resim must know the time base restarts
    node.sim.reset()
    node.sensors.reset()
    node.effort.reset()
    node.reset_run_state(keep_controller=True)
    node.paused = paused  # a reset while paused stays paused (it resumed, unasked: issue 22)
    node.outputs.publish(node.sim.sample())
    still = '; still paused' if paused else ''
    node.get_logger().info(f'reset at t = {t_before:.3f} s to the scenario\'s initial state '
                           f'(refuel/reset){still}')
    response.success = True
    response.message = f'reset to the scenario\'s initial state{still}'
    return response


def on_pause(node, request, response):
    was = node.paused
    node.paused = bool(request.data)
    if not node.paused:
        node.schedule_from_now()
    state = 'paused' if node.paused else 'running'
    node.get_logger().info(f'{state} at t = {node.sim.t:.3f} s (refuel/pause'
                           + (', no change)' if was == node.paused else ')'))
    response.success = True
    response.message = state
    return response


def on_step(node, request, response):
    if _holding(node, response):
        return response
    if not node.paused:
        response.success = False
        response.message = 'not paused: call refuel/pause with data: true first'
        return response
    node.advance()
    node.get_logger().info(f'stepped to t = {node.sim.t:.6f} s (refuel/step)')
    response.success, response.message = True, f't = {node.sim.t:.6f} s'
    return response
