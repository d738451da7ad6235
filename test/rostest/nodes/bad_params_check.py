#!/usr/bin/env python3
"""rostest: a node started with a bad parameter value exits at once with status 2 and one line naming the
parameter and the value (project4.ros.params.load_config_or_exit), and a misspelt parameter gets a warning
naming the closest known one; each node runs as a child process under a name of its own (private parameters
stay on the server after a run)."""
import subprocess
import sys
import unittest

import rostest

# (node, its private parameter assignments, what the message must name)
CASES = [
    ('amcl', ['_odom_model_type:=ackermann', '_use_map_topic:=true'], ['odom_model_type', 'ackermann']),
    ('amcl', ['_max_particles:=10', '_min_particles:=100', '_use_map_topic:=true'], ['max_particles']),
    ('slam', ['_minimumScore:=2.0'], ['minimumScore']),
    ('laser_scan_matcher', ['_kf_dist_linear:=-1.0'], ['kf_dist_linear']),
]


class BadParams(unittest.TestCase):
    def test_nodes_exit_with_status_2_and_name_the_parameter(self):
        for k, (node, params, words) in enumerate(CASES):
            with self.subTest(node=node, params=params):
                run = subprocess.run(['rosrun', 'project4', node, f'__name:={node}_bad{k}'] + params,
                                     capture_output=True, text=True, timeout=60)
                self.assertEqual(run.returncode, 2, run.stderr[-2000:])
                last = [line for line in run.stderr.splitlines() if line.strip()][-1]
                for w in words:
                    self.assertIn(w, last)
                self.assertNotIn('Traceback', run.stderr)

    def test_a_misspelt_parameter_is_named_with_the_closest_known_one(self):
        # The bad model type stops the node right after the start-up warnings.
        run = subprocess.run(['rosrun', 'project4', 'amcl', '__name:=amcl_misspelt', '_max_particle:=500',
                              '_odom_model_type:=ackermann', '_use_map_topic:=true'],
                             capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 2, run.stderr[-2000:])
        self.assertIn('amcl_misspelt: unknown parameter ~max_particle (did you mean max_particles?)', run.stderr)
        self.assertEqual(run.stderr.count('unknown parameter'), 1, run.stderr[-2000:])


if __name__ == '__main__':
    rostest.rosrun('project4', 'bad_params_check', BadParams, sys.argv)
