#!/usr/bin/env python3
"""Generate the self-contained JSON Schemas of crates/output/schemas/.

Foxglove's JSON loader does not resolve `$ref`, so every nested message type is
written out in full. The field structure follows Foxglove's published message
schemas (foxglove.SceneUpdate, foxglove.PointCloud, foxglove.FrameTransform);
the optional lineage/message-id fields of recent SDK versions are left out.

Run from anywhere:  python3 crates/output/schemas/generate.py
The generated files are committed; `cargo test -p cablespace-output` checks that
they parse, hold no `$ref`, and that written messages conform to them.
"""

import json
import pathlib

HERE = pathlib.Path(__file__).resolve().parent


def num(desc):
    return {"type": "number", "description": desc}


def obj(title, desc, props, required=None):
    return {
        "title": title,
        "description": desc,
        "type": "object",
        "properties": props,
        "required": list(props) if required is None else required,
    }


def time(desc):
    return {
        "title": "time",
        "description": desc,
        "type": "object",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
    }


def duration(desc):
    return {
        "title": "duration",
        "description": desc,
        "type": "object",
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
    }


def vector3(desc):
    return obj(
        "foxglove.Vector3",
        desc,
        {a: num(f"{a} component") for a in "xyz"},
    )


def point3(desc):
    return obj(
        "foxglove.Point3",
        desc,
        {a: num(f"{a} coordinate") for a in "xyz"},
    )


def quaternion(desc):
    return obj(
        "foxglove.Quaternion",
        desc,
        {a: num(f"{a} component") for a in "xyzw"},
    )


def pose(desc):
    return obj(
        "foxglove.Pose",
        desc,
        {
            "position": vector3("Position in the frame of reference"),
            "orientation": quaternion("Orientation in the frame of reference"),
        },
    )


def color(desc):
    return obj(
        "foxglove.Color",
        desc,
        {
            "r": num("Red, 0 to 1"),
            "g": num("Green, 0 to 1"),
            "b": num("Blue, 0 to 1"),
            "a": num("Alpha (opacity), 0 to 1"),
        },
    )


def enum(title, desc, values):
    return {
        "title": title,
        "description": desc,
        "oneOf": [
            {"title": name, "const": value, "description": d}
            for name, value, d in values
        ],
    }


def array(items, desc):
    return {"type": "array", "items": items, "description": desc}


def boolean(desc):
    return {"type": "boolean", "description": desc}


def string(desc):
    return {"type": "string", "description": desc}


def indices():
    return array(
        {"type": "integer", "minimum": 0},
        "Indices into `points` and `colors`; empty means 0, 1, ..., N-1",
    )


def arrow():
    return obj(
        "foxglove.ArrowPrimitive",
        "An arrow",
        {
            "pose": pose("Tail position; identity orientation points along +x"),
            "shaft_length": num("Shaft length"),
            "shaft_diameter": num("Shaft diameter"),
            "head_length": num("Head length"),
            "head_diameter": num("Head diameter"),
            "color": color("Colour of the arrow"),
        },
    )


def cube():
    return obj(
        "foxglove.CubePrimitive",
        "A box",
        {
            "pose": pose("Centre and orientation of the box"),
            "size": vector3("Edge lengths along each axis"),
            "color": color("Colour of the box"),
        },
    )


def sphere():
    return obj(
        "foxglove.SpherePrimitive",
        "A sphere or ellipsoid",
        {
            "pose": pose("Centre and orientation of the sphere"),
            "size": vector3("Diameter along each axis"),
            "color": color("Colour of the sphere"),
        },
    )


def cylinder():
    return obj(
        "foxglove.CylinderPrimitive",
        "A cylinder, elliptic cylinder or truncated cone",
        {
            "pose": pose("Centre and orientation; the flat faces are normal to z"),
            "size": vector3("Size of the bounding box"),
            "bottom_scale": num("Ratio (0-1) of the bottom face diameter to the box"),
            "top_scale": num("Ratio (0-1) of the top face diameter to the box"),
            "color": color("Colour of the cylinder"),
        },
    )


def line():
    return obj(
        "foxglove.LinePrimitive",
        "Points joined by line segments",
        {
            "type": enum(
                "foxglove.LineType",
                "How the points are joined",
                [
                    ("LINE_STRIP", 0, "0-1, 1-2, ..., (n-1)-n"),
                    ("LINE_LOOP", 1, "0-1, 1-2, ..., (n-1)-n, n-0"),
                    ("LINE_LIST", 2, "0-1, 2-3, 4-5, ..."),
                ],
            ),
            "pose": pose("Origin of the points in the frame of reference"),
            "thickness": num("Line thickness"),
            "scale_invariant": boolean(
                "Thickness in screen pixels (true) or in frame units (false)"
            ),
            "points": array(point3("A vertex"), "Vertices of the line"),
            "color": color("Colour of the whole line, unless `colors` is non-empty"),
            "colors": array(
                color("Colour of one vertex"),
                "Per-vertex colours; empty or as long as `points`",
            ),
            "indices": indices(),
        },
    )


def triangles():
    return obj(
        "foxglove.TriangleListPrimitive",
        "A set of triangles",
        {
            "pose": pose("Origin of the vertices in the frame of reference"),
            "points": array(point3("A vertex"), "Vertices, taken three at a time"),
            "color": color("Colour of the whole shape, unless `colors` is non-empty"),
            "colors": array(
                color("Colour of one vertex"),
                "Per-vertex colours; empty or as long as `points`",
            ),
            "indices": indices(),
        },
    )


def text():
    return obj(
        "foxglove.TextPrimitive",
        "A text label",
        {
            "pose": pose("Centre of the text box; identity orientation: xy-plane, +x"),
            "billboard": boolean("Always face the camera (true) or follow the pose"),
            "font_size": num("Height of one line of text"),
            "scale_invariant": boolean(
                "Font size in screen pixels (true) or in frame units (false)"
            ),
            "color": color("Colour of the text"),
            "text": string("The text"),
        },
    )


def model():
    data = string("Embedded model file; one of `url` and `data` is non-empty")
    data["contentEncoding"] = "base64"
    return obj(
        "foxglove.ModelPrimitive",
        "A 3-D model loaded from a URL or embedded data",
        {
            "pose": pose("Origin of the model"),
            "scale": vector3("Scale along each axis"),
            "color": color("Colour used when `override_color` is true"),
            "override_color": boolean("Use `color` instead of the model's materials"),
            "url": string("URL of the model file"),
            "media_type": string("Media type of the embedded data, e.g. model/gltf-binary"),
            "data": data,
        },
    )


def key_value():
    return obj(
        "foxglove.KeyValuePair",
        "A key and its value",
        {"key": string("Key"), "value": string("Value")},
    )


def scene_update():
    deletion = obj(
        "foxglove.SceneEntityDeletion",
        "Removes entities published earlier on the same topic",
        {
            "timestamp": time("Only matching entities older than this are deleted"),
            "type": enum(
                "foxglove.SceneEntityDeletionType",
                "What to delete",
                [
                    ("MATCHING_ID", 0, "The entity whose `id` matches"),
                    ("ALL", 1, "All entities of the topic"),
                ],
            ),
            "id": string("Entity id, used when `type` is MATCHING_ID"),
        },
    )
    entity = obj(
        "foxglove.SceneEntity",
        "One visual element of a 3-D scene, made of primitives in one frame",
        {
            "timestamp": time("Time of the entity"),
            "frame_id": string("Frame of reference"),
            "id": string("Entity id; replaces an earlier entity of the topic with this id"),
            "lifetime": duration("Time after which the entity is removed; zero: never"),
            "frame_locked": boolean(
                "Follow `frame_id` as it moves (true) or stay fixed in the fixed frame"
            ),
            "metadata": array(key_value(), "User metadata; keys are unique"),
            "arrows": array(arrow(), "Arrows"),
            "cubes": array(cube(), "Boxes"),
            "spheres": array(sphere(), "Spheres"),
            "cylinders": array(cylinder(), "Cylinders"),
            "lines": array(line(), "Lines"),
            "triangles": array(triangles(), "Triangle lists"),
            "texts": array(text(), "Texts"),
            "models": array(model(), "Models"),
        },
    )
    return obj(
        "foxglove.SceneUpdate",
        "Changes to the entities of a 3-D scene",
        {
            "deletions": array(deletion, "Entities to delete (applied first)"),
            "entities": array(entity, "Entities to add or replace"),
        },
    )


def point_cloud():
    field = obj(
        "foxglove.PackedElementField",
        "One field of every element of a packed byte array",
        {
            "name": string("Field name"),
            "offset": {
                "type": "integer",
                "minimum": 0,
                "description": "Byte offset of the field within an element",
            },
            "type": enum(
                "foxglove.NumericType",
                "Numeric type of the field (little-endian)",
                [
                    ("UNKNOWN", 0, "Unknown"),
                    ("UINT8", 1, "Unsigned 8-bit integer"),
                    ("INT8", 2, "Signed 8-bit integer"),
                    ("UINT16", 3, "Unsigned 16-bit integer"),
                    ("INT16", 4, "Signed 16-bit integer"),
                    ("UINT32", 5, "Unsigned 32-bit integer"),
                    ("INT32", 6, "Signed 32-bit integer"),
                    ("FLOAT32", 7, "32-bit float"),
                    ("FLOAT64", 8, "64-bit float"),
                ],
            ),
        },
    )
    data = string("Packed points, `point_stride` bytes each, described by `fields`")
    data["contentEncoding"] = "base64"
    return obj(
        "foxglove.PointCloud",
        "Points with optional extra fields such as colour",
        {
            "timestamp": time("Time of the point cloud"),
            "frame_id": string("Frame of reference"),
            "pose": pose("Origin of the points in the frame of reference"),
            "point_stride": {
                "type": "integer",
                "minimum": 0,
                "description": "Bytes from one point to the next in `data`",
            },
            "fields": array(
                field,
                "Fields of a point: two or three of x, y, z for the position; "
                "red, green, blue, alpha for its colour",
            ),
            "data": data,
        },
    )


def frame_transform():
    return obj(
        "foxglove.FrameTransform",
        "Pose of a child frame in a parent frame: p_parent = translation + rotation * p_child",
        {
            "timestamp": time("Time of the transform"),
            "parent_frame_id": string("Parent frame"),
            "child_frame_id": string("Child frame"),
            "translation": vector3("Origin of the child frame in the parent frame"),
            "rotation": quaternion("Orientation of the child frame in the parent frame"),
        },
    )


def ranking():
    def integer(desc, minimum=0):
        return {"type": "integer", "minimum": minimum, "description": desc}

    return {
        "title": "cablespace.Ranking",
        "description": "One ranked cable arrangement of a search",
        "type": "object",
        "properties": {
            "rank": integer("Rank, 1 = best", 1),
            "id": integer("Arrangement id (docs/model.md §6)"),
            "r_s": num("Workspace ratio R_S = N_S / N (eq. 28)"),
            "feasible_points": integer("N_S, the number of feasible grid points"),
            "points": integer("N, the number of grid points"),
            "singles": array(string("Anchor name"), "Anchors of the single cables"),
            "exits": array(
                string("Exit name"), "Exit of each cable, in cable order"
            ),
            "label": string("Human-readable summary"),
        },
        "required": ["rank", "id", "r_s"],
        "additionalProperties": True,
    }


def generic_json():
    return {
        "title": "cablespace.Json",
        "description": "A free-form JSON object",
        "type": "object",
        "additionalProperties": True,
    }


def main():
    files = {
        "SceneUpdate.json": scene_update(),
        "PointCloud.json": point_cloud(),
        "FrameTransform.json": frame_transform(),
        "Ranking.json": ranking(),
        "Json.json": generic_json(),
    }
    for name, schema in files.items():
        text = json.dumps(schema, indent=2) + "\n"
        assert "$ref" not in text
        (HERE / name).write_text(text)


if __name__ == "__main__":
    main()
