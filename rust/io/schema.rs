//! The protobuf messages of an embcore log and their self-describing schema.
//!
//! Two topics: `/embcore/blocks` carries [`ColumnBlock`]s — full-rate columns, a few hundred
//! rows per message, for fast analysis — and `/embcore/preview` carries one decimated
//! preview row per message (`embcore.Sample` for closed-loop runs, `embcore.DriveSample` for
//! drive cycles, see [`LogLayout`]), which Foxglove and rerun plot directly. Schemas are
//! `FileDescriptorSet`s built here (no protoc needed), so any protobuf-aware MCAP reader can
//! decode the messages.

use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

/// One named column of a block.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Column {
    #[prost(string, tag = "1")]
    pub name: String,
    #[prost(double, repeated, tag = "2")]
    pub values: Vec<f64>,
}

/// Consecutive rows of every channel, column by column.
#[derive(Clone, PartialEq, prost::Message)]
pub struct ColumnBlock {
    /// Index of the block's first row in the run.
    #[prost(uint64, tag = "1")]
    pub first_row: u64,
    #[prost(message, repeated, tag = "2")]
    pub columns: Vec<Column>,
}

/// The channels every closed-loop log holds, in column order (SI units).
pub const CHANNELS: [&str; 11] = [
    "time",
    "clamp_force_reference",
    "clamp_force",
    "measured_clamp_force",
    "motor_angle",
    "motor_speed",
    "measured_motor_speed",
    "torque_reference",
    "motor_torque",
    "current",
    "voltage",
];

/// The channels of a drive-cycle log (`crate::drive::run::DriveColumns`), in column order (SI units).
pub const DRIVE_CHANNELS: [&str; 22] = [
    "time",
    "cycle_speed",
    "vehicle_speed",
    "wheel_speed",
    "wheel_slip",
    "disc_angle",
    "tyre_force",
    "drive_torque",
    "brake_torque_reference",
    "brake_torque",
    "measured_brake_torque",
    "torque_variation",
    "clamp_force_reference",
    "clamp_force",
    "motor_angle",
    "motor_speed",
    "torque_reference",
    "motor_torque",
    "current",
    "voltage",
    "compensating",
    "braking",
];

/// Which channels a log holds and the name of its decimated preview message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogLayout {
    /// Protobuf message of one preview row (package `embcore`); field k + 1 is `channels[k]`.
    pub sample_message: &'static str,
    /// Column names, `time` first.
    pub channels: &'static [&'static str],
}

/// Closed-loop runs (`crate::sim::closed_loop`).
pub const CLOSED_LOOP: LogLayout = LogLayout { sample_message: "Sample", channels: &CHANNELS };
/// Drive-cycle runs (`crate::drive`).
pub const DRIVE: LogLayout = LogLayout { sample_message: "DriveSample", channels: &DRIVE_CHANNELS };
/// Every layout the reader knows.
pub const LAYOUTS: [LogLayout; 2] = [CLOSED_LOOP, DRIVE];

/// One preview row as a protobuf message of `layout.sample_message`: field k + 1 = `values[k]`
/// (double). Zeros are written too (valid proto3; readers decode them as the default).
/// Encode the [`ColumnBlock`] of `first_row` and `columns` (name, values) into `out` (cleared),
/// byte for byte as `ColumnBlock { .. }.encode_to_vec()`, without copying the values into owned
/// columns first.
pub fn encode_block<'a>(first_row: u64, columns: impl Iterator<Item = (&'a str, &'a [f64])>, out: &mut Vec<u8>) {
    use prost::encoding::{double, encode_key, encode_varint, encoded_len_varint, key_len, uint64, WireType};
    out.clear();
    if first_row != 0 {
        uint64::encode(1, &first_row, out);
    }
    for (name, values) in columns {
        let name_len = if name.is_empty() { 0 } else { key_len(1) + encoded_len_varint(name.len() as u64) + name.len() };
        encode_key(2, WireType::LengthDelimited, out);
        encode_varint((name_len + double::encoded_len_packed(2, values)) as u64, out);
        if !name.is_empty() {
            encode_key(1, WireType::LengthDelimited, out);
            encode_varint(name.len() as u64, out);
            out.extend_from_slice(name.as_bytes());
        }
        double::encode_packed(2, values, out);
    }
}

pub fn encode_sample(values: impl Iterator<Item = f64>, out: &mut Vec<u8>) {
    out.clear();
    for (k, v) in values.enumerate() {
        prost::encoding::double::encode(k as u32 + 1, &v, out);
    }
}

fn field(name: &str, number: i32, kind: Type, label: Label, type_name: Option<&str>) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(number),
        label: Some(label as i32),
        r#type: Some(kind as i32),
        type_name: type_name.map(Into::into),
        json_name: Some(name.into()),
        ..Default::default()
    }
}

/// The FileDescriptorSet of `embcore/log.proto` (package `embcore`) with `layout`'s preview
/// message, encoded.
pub fn descriptor_set(layout: &LogLayout) -> Vec<u8> {
    let column = DescriptorProto {
        name: Some("Column".into()),
        field: vec![
            field("name", 1, Type::String, Label::Optional, None),
            field("values", 2, Type::Double, Label::Repeated, None),
        ],
        ..Default::default()
    };
    let block = DescriptorProto {
        name: Some("ColumnBlock".into()),
        field: vec![
            field("first_row", 1, Type::Uint64, Label::Optional, None),
            field("columns", 2, Type::Message, Label::Repeated, Some(".embcore.Column")),
        ],
        ..Default::default()
    };
    let sample = DescriptorProto {
        name: Some(layout.sample_message.into()),
        field: layout
            .channels
            .iter()
            .enumerate()
            .map(|(k, name)| field(name, k as i32 + 1, Type::Double, Label::Optional, None))
            .collect(),
        ..Default::default()
    };
    let file = FileDescriptorProto {
        name: Some("embcore/log.proto".into()),
        package: Some("embcore".into()),
        message_type: vec![column, block, sample],
        syntax: Some("proto3".into()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}
