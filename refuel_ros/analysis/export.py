"""``refuel export LOG --csv DIR``: one CSV file per topic, a column per component."""
import csv
from pathlib import Path


def columns(topic_arrays):
    """(header names, rows) of one topic: t_s, then every field component."""
    names, data = ['t_s'], [topic_arrays.t]
    for name, values in topic_arrays.fields.items():
        flat = values.reshape(len(values), -1)
        if flat.shape[1] == 1:
            names.append(name)
        elif name == 'data' and topic_arrays.labels:
            names.extend(topic_arrays.labels)
        else:
            names.extend(f'{name}_{i}' for i in range(flat.shape[1]))
        data.extend(flat.T)
    return names, list(zip(*data))


def export_csv(arrays, out_dir):
    """Write every topic of arrays ({topic: TopicArrays}) to out_dir; returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for topic, topic_arrays in sorted(arrays.items()):
        path = out_dir / (topic.strip('/').replace('/', '__') + '.csv')
        names, rows = columns(topic_arrays)
        with open(path, 'w', newline='', encoding='utf-8') as f:
            writer = csv.writer(f)
            writer.writerow(names)
            writer.writerows(rows)
        paths.append(path)
    return paths
