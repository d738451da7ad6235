"""Every launch file and rostest file is well-formed XML whose project4 nodes and files exist.

roslaunch only finds such mistakes when the file is launched (an XML comment holding "--" made one rostest
fail before any node started); this checks them all without a ROS master.
"""
import os
import re
import xml.etree.ElementTree as ET

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FILES = sorted([os.path.join('launch', f) for f in os.listdir(os.path.join(ROOT, 'launch')) if f.endswith('.launch')]
               + [os.path.join('test', 'rostest', f) for f in os.listdir(os.path.join(ROOT, 'test', 'rostest'))
                  if f.endswith('.test')])
EXECUTABLE_DIRS = ('scripts', os.path.join('test', 'rostest', 'nodes'))
FIND = re.compile(r'\$\(find project4\)/([^\s"$]+)')


def _tree(path):
    return ET.parse(os.path.join(ROOT, path)).getroot()


def test_there_are_launch_and_rostest_files():
    assert any(f.startswith('launch') for f in FILES) and any(f.endswith('.test') for f in FILES)


@pytest.mark.parametrize('path', FILES)
def test_file_parses_as_a_launch_document(path):
    assert _tree(path).tag == 'launch'


@pytest.mark.parametrize('path', FILES)
def test_project4_node_types_are_executables_of_the_package(path):
    for el in _tree(path).iter():
        if el.tag in ('node', 'test') and el.get('pkg') == 'project4':
            found = [os.path.join(ROOT, d, el.get('type')) for d in EXECUTABLE_DIRS]
            assert any(os.path.isfile(f) and os.access(f, os.X_OK) for f in found), (path, el.get('type'))


@pytest.mark.parametrize('path', FILES)
def test_files_found_in_the_package_exist(path):
    with open(os.path.join(ROOT, path), encoding='utf-8') as f:
        text = f.read()
    for rel in FIND.findall(text):
        assert os.path.exists(os.path.join(ROOT, rel)), (path, rel)
