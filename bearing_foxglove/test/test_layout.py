"""The shipped layout refers only to what the suite publishes, with panels that both
Foxglove and Lichtblick have.

Independent sources: the topic table of docs/architecture.md, the .msg files, and the
panel catalogue of Lichtblick (``packages/suite-base/src/panels/index.ts``, which keeps the
panel types of Foxglove Studio, so current Foxglove reads the same layout).
"""
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / 'bearing_foxglove' / 'layouts' / 'bearing_rig.json'


def _leaves(node):
    if isinstance(node, str):
        return [node]
    return _leaves(node['first']) + _leaves(node['second'])


def _suite_topics():
    text = (ROOT / 'docs' / 'architecture.md').read_text()
    rows = re.findall(r'^\| `([^`]+)` \| (\w+/\w+)', text, flags=re.M)
    return {('/' + t.lstrip('/')): typ for t, typ in rows}


def _fields(type_name):
    pkg, name = type_name.split('/')
    if pkg != 'bearing_msgs':
        return None
    text = (ROOT / 'bearing_msgs' / 'msg' / f'{name}.msg').read_text()
    return {ln.split()[1] for ln in text.splitlines()
            if ln.strip() and not ln.startswith('#') and '=' not in ln.split('#')[0]}


# Panel types of Lichtblick's catalogue that the layout may use (built-in in Foxglove too).
LICHTBLICK_PANELS = {'Plot', 'StateTransitions', 'RawMessages', 'DiagnosticSummary',
                     'DiagnosticStatusPanel', 'Table', 'Indicator', 'Gauge', 'RosOut'}
# What Lichtblick's layout browser writes for a new layout (LayoutData): the keys an
# imported file carries.
LAYOUT_DATA_KEYS = {'configById', 'globalVariables', 'userNodes', 'playbackConfig', 'layout'}


def test_every_panel_is_placed_and_configured():
    doc = json.loads(LAYOUT.read_text())
    assert sorted(_leaves(doc['layout'])) == sorted(doc['configById'])


def test_lichtblick_reads_the_layout():
    doc = json.loads(LAYOUT.read_text())
    assert set(doc) == LAYOUT_DATA_KEYS
    assert {pid.split('!')[0] for pid in doc['configById']} <= LICHTBLICK_PANELS
    # Diagnostics detail opens on the diagnostic node's triaxial status: name and hardware
    # id as the node writes them (node name + sensor; rig id + sensor, bearing_diag.status).
    detail = doc['configById']['DiagnosticStatusPanel!diag']
    assert (detail['selectedName'], detail['selectedHardwareId']) == ('/diagnostic: triaxial',
                                                                      'rig/triaxial')


def test_scripts_read_suite_topics_and_panels_read_existing_fields():
    doc = json.loads(LAYOUT.read_text())
    topics = _suite_topics()
    assert '/accel/triaxial' in topics and '/diagnostics' in topics     # the table parsed
    outputs = set()
    for node in doc['userNodes'].values():
        src = node['sourceCode']
        inputs = re.findall(r'"(/[^"]+)"', re.search(r'inputs = \[([^\]]*)\]', src).group(1))
        assert inputs and all(t in topics for t in inputs), inputs
        out = re.search(r'output = "([^"]+)"', src).group(1)
        assert out.startswith('/studio_script/')       # Foxglove's rule for script outputs
        outputs.add(out)
        # every field the script reads exists in one of its input types
        fields = set().union(*(_fields(topics[t]) for t in inputs))
        used = set(re.findall(r'\bm\.(\w+)', src))
        assert used and used <= fields, (out, used - fields)
    text = json.dumps(doc['configById'])
    for path in re.findall(r'"(?:value|topicPath|topicToRender)": "(/[^"{.]+)', text):
        if path.startswith('/studio_script/'):
            assert path in outputs, path
        else:
            assert path in topics, path
    for field in re.findall(r'/fault_detection(?:\{[^}]*\})*\.(\w+)', text) + \
            re.findall(r'\{(\w+)==', text):
        assert field in _fields('bearing_msgs/FaultDetection'), field
