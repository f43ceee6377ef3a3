//! What the file-format tests share.

use serde_json::Value;

/// `value` with the key `from` of the object at JSON `pointer` renamed to
/// `to`: a file with a misspelt key.
pub fn with_key_renamed(value: &Value, pointer: &str, from: &str, to: &str) -> Value {
    let mut v = value.clone();
    let object = v.pointer_mut(pointer).unwrap().as_object_mut().unwrap();
    let moved = object.remove(from).unwrap();
    object.insert(to.into(), moved);
    v
}
