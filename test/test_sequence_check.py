"""Loss counting from publication sequence numbers (ros/sequence.py), without DDS."""
from refuel_ros.ros.sequence import SequenceCheck


def _info(number, gid=b'A'):
    return {'publication_sequence_number': number,
            'publisher_gid': {'implementation_identifier': 'rmw_fastrtps_cpp', 'data': gid}}


def test_gaps_between_received_samples_are_lost_and_the_head_is_before_start():
    check = SequenceCheck()
    check.add_topic('/t')
    gaps = [check.note('/t', _info(n)) for n in (5, 6, 9, 10, 20)]
    assert gaps == [0, 0, 2, 0, 9]
    assert check.lost == {'/t': 11} and check.before_start == {'/t': 4}
    assert check.counts('/t')


def test_each_publisher_is_counted_on_its_own():
    check = SequenceCheck()
    check.add_topic('/t')
    for number, gid in ((1, b'A'), (1, b'B'), (3, b'A'), (2, b'B'), (4, b'B')):
        check.note('/t', _info(number, gid))
    assert check.lost == {'/t': 2}  # A's 2 and B's 3


def test_a_repeated_or_older_number_is_not_a_loss_and_does_not_go_back():
    check = SequenceCheck()
    check.add_topic('/t')
    for number in (1, 2, 2, 1, 3):
        check.note('/t', _info(number))
    assert check.lost == {'/t': 0}


def test_samples_without_numbers_leave_the_topic_to_the_middleware_events():
    check = SequenceCheck()
    check.add_topic('/t')
    assert check.note('/t', {'publication_sequence_number': None, 'publisher_gid': None}) == 0
    unsupported = (1 << 64) - 1  # RMW_MESSAGE_INFO_SEQUENCE_NUMBER_UNSUPPORTED
    assert check.note('/t', _info(unsupported)) == 0
    assert not check.counts('/t') and check.lost == {'/t': 0}
    assert not SequenceCheck().counts('/never_heard')
