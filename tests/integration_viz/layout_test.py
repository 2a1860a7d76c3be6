#!/usr/bin/python3
"""deploy/foxglove/dozer-layout.json names only what dozer publishes: every topic it shows is one
a dozer executable writes (the "rt/" DDS prefix is what ROS 2 tools strip), and every message
path it plots is a field of that topic's IDL type. Usage: layout_test.py SOURCE_DIR"""
import json
import os
import re
import sys

src = sys.argv[1]
layout = json.load(open(os.path.join(src, 'deploy/foxglove/dozer-layout.json')))

# Topics the code writes: "rt/..." string literals next to a Writer in the sources.
written = set()
for root in ('services', 'common'):
    for d, _, files in os.walk(os.path.join(src, root)):
        for f in files:
            if f.endswith('.cpp') and '/test' not in d:
                text = open(os.path.join(d, f), encoding='utf-8').read()
                written.update('/' + t for t in re.findall(r'"rt/([a-z0-9_/]+)"', text))


def idl_fields(type_path):
    text = open(os.path.join(src, 'idl', type_path)).read()
    body = text[text.rindex('struct'):]
    return set(re.findall(r'^\s*[\w:<>, ]+?\s+(\w+);', body, re.M))


types = {'/dozer/control/status': 'dozer_msgs/msg/ControlStatus.idl'}
failures = []
topics = set()


def walk(v):
    if isinstance(v, dict):
        for k, x in v.items():
            if isinstance(k, str) and k.startswith('/'):
                topics.add(k)
            walk(x)
    elif isinstance(v, list):
        for x in v:
            walk(x)
    elif isinstance(v, str) and v.startswith('/'):
        topics.add(v)


walk(layout['configById'])
for t in sorted(topics):
    topic, _, field = t.partition('.')
    if topic not in written:
        failures.append(f'{topic}: no dozer executable writes it (rt{topic})')
    if field:
        fields = idl_fields(types[topic]) if topic in types else set()
        if field not in fields:
            failures.append(f'{t}: {field} is not a field of {types.get(topic, "a known type")}')
    print(('FAIL ' if any(f.startswith(topic) for f in failures) else 'ok   ') + t)
for f in failures:
    print('FAIL', f)
sys.exit(1 if failures else 0)
