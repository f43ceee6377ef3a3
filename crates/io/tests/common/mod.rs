//! What the file-format tests share.

use serde_json::Value;
use tempfile::TempDir;

/// A fresh scratch folder named after `name`, removed with everything in it
/// when the value returned is dropped: keep it bound while the test uses it.
#[allow(dead_code)]
pub fn temp_dir(name: &str) -> TempDir {
    tempfile::Builder::new()
        .prefix(&format!("drape-io-{name}-"))
        .tempdir()
        .unwrap()
}

/// `value` with the key `from` of the object at JSON `pointer` renamed to
/// `to`: a file with a misspelt key.
#[allow(dead_code)]
pub fn with_key_renamed(value: &Value, pointer: &str, from: &str, to: &str) -> Value {
    let mut v = value.clone();
    let object = v.pointer_mut(pointer).unwrap().as_object_mut().unwrap();
    let moved = object.remove(from).unwrap();
    object.insert(to.into(), moved);
    v
}
