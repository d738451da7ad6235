#!/usr/bin/env python3
"""rostest node: tools/make_track + tools/evaluate on random tracks; each run completes its lap cleanly.

The track seeds name the scenarios (maps); the runs' own draws take the shifted seed (P4_TEST_SEED_SHIFT)."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import rospkg
import rospy
import rostest

from project4.testing import shifted_seed

ROOT = rospkg.RosPack().get_path('project4')


class RandomTracks(unittest.TestCase):
    def test_tracks(self):
        seeds = rospy.get_param('~seeds', [3, 7])
        with tempfile.TemporaryDirectory() as tmp:
            for seed in seeds:
                base = os.path.join(tmp, f't{seed}')
                subprocess.run([sys.executable, os.path.join(ROOT, 'tools', 'make_track'), '--seed', str(seed),
                                '--out', base], check=True, timeout=60)
                report = base + '_report.json'
                run = subprocess.run([sys.executable, os.path.join(ROOT, 'tools', 'evaluate'), '--map', base + '.yaml',
                                      '--laps', '1', '--report', report, '--no-png',
                                      '--seed', str(shifted_seed(1))], timeout=500,
                                     capture_output=True, text=True)
                self.assertEqual(run.returncode, 0, run.stderr[-2000:])
                with open(report) as f:
                    r = json.load(f)
                self.assertTrue(r['completed'], f'seed {seed}: {json.dumps(r)[:1500]}')
                self.assertEqual(r['collisions'], 0)
                self.assertEqual(r['laps_completed'], 1)


if __name__ == '__main__':
    rospy.init_node('project4_random_tracks_check')
    rostest.rosrun('project4', 'project4_random_tracks_check', RandomTracks)
