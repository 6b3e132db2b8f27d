//! The protobuf messages of an embcore log and their self-describing schema.
//!
//! Two topics: `/embcore/blocks` carries [`ColumnBlock`]s — full-rate columns, a few hundred
//! rows per message, for fast analysis — and `/embcore/preview` carries one decimated
//! [`Sample`] per message, which Foxglove and rerun plot directly. Schemas are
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

/// One decimated row: field k + 1 is `CHANNELS[k]`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Sample {
    #[prost(double, tag = "1")]
    pub time: f64,
    #[prost(double, tag = "2")]
    pub clamp_force_reference: f64,
    #[prost(double, tag = "3")]
    pub clamp_force: f64,
    #[prost(double, tag = "4")]
    pub measured_clamp_force: f64,
    #[prost(double, tag = "5")]
    pub motor_angle: f64,
    #[prost(double, tag = "6")]
    pub motor_speed: f64,
    #[prost(double, tag = "7")]
    pub measured_motor_speed: f64,
    #[prost(double, tag = "8")]
    pub torque_reference: f64,
    #[prost(double, tag = "9")]
    pub motor_torque: f64,
    #[prost(double, tag = "10")]
    pub current: f64,
    #[prost(double, tag = "11")]
    pub voltage: f64,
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

/// The FileDescriptorSet of `embcore/log.proto` (package `embcore`), encoded.
pub fn descriptor_set() -> Vec<u8> {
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
        name: Some("Sample".into()),
        field: CHANNELS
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
