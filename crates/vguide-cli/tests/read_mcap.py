"""Reads an MCAP file with the `mcap` Python package (a reader that is not ours) and prints
JSON: message counts per topic, the first and last /vguide/state log times (ns), whether
the file had to be read as a stream because it was cut short, the `vguide` metadata record,
the /vguide/config message parsed as JSON, and the number of properties in each schema."""
import json
import sys

from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

path = sys.argv[1]
counts, first, last, truncated = {}, None, None, False
metadata, config, schema_properties = {}, None, {}
try:
    with open(path, "rb") as f:
        reader = make_reader(f)
        for _schema, channel, message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/vguide/config":
                config = json.loads(message.data)
            if channel.topic == "/vguide/state":
                first = message.log_time if first is None else first
                last = message.log_time
        for record in reader.iter_metadata():
            if record.name == "vguide":
                metadata = dict(record.metadata)
        for schema in reader.get_summary().schemas.values():
            schema_properties[schema.name] = len(json.loads(schema.data).get("properties", {}))
except Exception:
    # A killed run has no summary or footer: read record by record up to the cut.
    truncated, counts, first, last = True, {}, None, None
    topics = {}
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    topic = topics.get(record.channel_id, "?")
                    counts[topic] = counts.get(topic, 0) + 1
                    if topic == "/vguide/state":
                        first = record.log_time if first is None else first
                        last = record.log_time
        except Exception:
            pass
print(json.dumps({"counts": counts, "first_ns": first, "last_ns": last, "truncated": truncated,
                  "metadata": metadata, "config": config, "schema_properties": schema_properties}))
